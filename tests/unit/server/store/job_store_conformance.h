#pragma once
// What every JobStore promises (job_store.h), as tests run against each implementation: the
// SQLite store in the unit tests, the PostgreSQL store against a real server in
// postgres_job_store_test.cpp. An implementation instantiates JobStoreConformance with a
// factory giving a fresh, empty store per test.

#include <functional>
#include <memory>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "server/store/job_store.h"

namespace orbitlab::server::testing {

struct StoreFactory {
  std::string name;
  // A fresh, empty store.
  std::function<std::unique_ptr<JobStore>()> make;
  std::function<void()> clean_up = [] {};  // after the store is closed
};

class JobStoreConformance : public ::testing::TestWithParam<StoreFactory> {
 protected:
  void SetUp() override { store_ = GetParam().make(); }
  void TearDown() override {
    store_.reset();
    GetParam().clean_up();
  }
  std::unique_ptr<JobStore> store_;
};

// Samples t = k s with one value 10 k, k = from .. from + count - 1; and the times of samples.
std::vector<v1::Sample> samples(int from, int count);
std::vector<double> times(const std::vector<v1::Sample>& samples);
// Claims the store's next job (it must be `id`) and runs it to SUCCEEDED with `count` samples of
// 12 values each, appended 1000 at a time: a result of about 100 bytes a sample.
void run_with_samples(JobStore& store, const std::string& id, int count);

inline void PrintTo(const StoreFactory& factory, std::ostream* out) { *out << factory.name; }

inline std::string factory_name(const ::testing::TestParamInfo<StoreFactory>& info) { return info.param.name; }

}  // namespace orbitlab::server::testing
