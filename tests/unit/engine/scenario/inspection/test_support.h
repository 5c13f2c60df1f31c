#pragma once
// What the inspection mode tests share: a sink that records everything, a control that can stop
// after some polls, one that runs parallel_for on two threads, and a summary look-up.

#include <cmath>
#include <functional>
#include <optional>
#include <thread>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "engine/scenario/inspection_scenario.h"

namespace orbitlab::scenario::inspection_test {

using ::testing::AllOf;
using ::testing::Contains;
using ::testing::Field;
using In = InspectionScenarioInput;

struct Recorder : SampleSink {
  std::optional<ColumnInfo> abscissa;
  std::vector<ColumnInfo> columns;
  std::vector<double> t;
  std::vector<std::vector<double>> rows;
  void on_abscissa(const ColumnInfo& a) override { abscissa = a; }
  void on_columns(const std::vector<ColumnInfo>& c) override { columns = c; }
  void on_sample(double time, std::span<const double> v) override {
    t.push_back(time);
    rows.emplace_back(v.begin(), v.end());
  }
};
struct Control : RunControl {
  long stop_after = -1;
  mutable long polls = 0;
  double progress = 0;
  bool stop_requested() const override { return stop_after >= 0 && ++polls > stop_after; }
  void on_progress(double f) override { progress = f; }
};

inline double summary(const RunOutcome& out, const std::string& name) {
  for (const auto& m : out.summary) {
    if (m.name == name) return m.value;
  }
  ADD_FAILURE() << "no summary metric " << name;
  return NAN;
}

struct TwoThreads : Control {
  void parallel_for(int count, const std::function<void(int)>& task) override {
    std::thread other([&] { for (int k = 1; k < count; k += 2) task(k); });
    for (int k = 0; k < count; k += 2) task(k);
    other.join();
  }
};

}  // namespace orbitlab::scenario::inspection_test
