#pragma once
// A SampleSink that keeps a scenario's rows by column name, and a RunControl that never stops:
// for validation tests that run a scenario the way the server does and read its table.
#include <cmath>
#include <span>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "engine/scenario/run.h"

namespace orbitlab::testing {

struct ScenarioTable : scenario::SampleSink {
  std::vector<scenario::ColumnInfo> columns;
  std::vector<double> abscissa;
  std::vector<std::vector<double>> rows;
  void on_columns(const std::vector<scenario::ColumnInfo>& c) override { columns = c; }
  void on_sample(double x, std::span<const double> v) override {
    abscissa.push_back(x);
    rows.emplace_back(v.begin(), v.end());
  }
  std::vector<double> column(const std::string& name) const {
    for (std::size_t k = 0; k < columns.size(); ++k) {
      if (columns[k].name == name) {
        std::vector<double> c;
        for (const auto& r : rows) c.push_back(r[k]);
        return c;
      }
    }
    ADD_FAILURE() << "no column " << name;
    return std::vector<double>(rows.size(), NAN);
  }
  double at(std::size_t row, const std::string& name) const { return column(name).at(row); }
};

struct NeverStop : scenario::RunControl {
  bool stop_requested() const override { return false; }
  void on_progress(double) override {}
};

inline double summary_value(const scenario::RunOutcome& out, const std::string& name) {
  for (const auto& m : out.summary) {
    if (m.name == name) return m.value;
  }
  ADD_FAILURE() << "no summary metric " << name;
  return NAN;
}

}  // namespace orbitlab::testing
