#pragma once
// What the engine-level benchmarks share: a run nobody stops and a sink that keeps every sample.
#include <span>
#include <vector>

#include "engine/scenario/run.h"

namespace orbitlab::bench {

class NoControl final : public scenario::RunControl {
 public:
  bool stop_requested() const override { return false; }
  void on_progress(double) override {}
};

class KeepingSink final : public scenario::SampleSink {
 public:
  void on_columns(const std::vector<scenario::ColumnInfo>& c) override { columns = c; }
  void on_sample(double t, std::span<const double> values) override {
    abscissa.push_back(t);
    rows.emplace_back(values.begin(), values.end());
  }
  std::vector<scenario::ColumnInfo> columns;
  std::vector<double> abscissa;
  std::vector<std::vector<double>> rows;
};

}  // namespace orbitlab::bench
