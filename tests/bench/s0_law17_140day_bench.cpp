// Benchmark of issue 4: the preset s0-law17-140day (full model, law (17), 140 days) on one core.
// Runs the preset exactly as the server does (JobSpec -> run_spec) with a sink that keeps
// nothing but running maxima, after a reference run at half the step; reports wall time, peak
// memory (getrusage) and the step-halving differences of the angles and the wheel momentum.
//   build/tests/s0_law17_140day_bench [--days D] [--step S]
// Not a test: run by hand and report the figures in the issue note.
#include <sys/resource.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>
#include <vector>

#include "server/jobs/scenario_runner.h"
#include "server/presets.h"

namespace {

using namespace orbitlab;

class NoControl final : public scenario::RunControl {
 public:
  bool stop_requested() const override { return false; }
  void on_progress(double) override {}
};

// Keeps every sample (the reference run only).
class KeepingSink final : public scenario::SampleSink {
 public:
  void on_columns(const std::vector<scenario::ColumnInfo>& c) override { columns = c; }
  void on_sample(double, std::span<const double> values) override {
    rows.emplace_back(values.begin(), values.end());
  }
  std::vector<scenario::ColumnInfo> columns;
  std::vector<std::vector<double>> rows;
};

// Compares each sample with the reference as it arrives; holds no history of its own.
class ComparingSink final : public scenario::SampleSink {
 public:
  explicit ComparingSink(const KeepingSink& reference) : reference_(reference) {}
  void on_columns(const std::vector<scenario::ColumnInfo>& c) override {
    max_difference.assign(c.size(), 0.0);
    max_value.assign(c.size(), 0.0);
  }
  void on_sample(double, std::span<const double> values) override {
    const std::vector<double>& ref = reference_.rows.at(count_++);
    for (std::size_t i = 0; i < values.size(); ++i) {
      max_difference[i] = std::max(max_difference[i], std::abs(values[i] - ref[i]));
      max_value[i] = std::max(max_value[i], std::abs(values[i]));
    }
  }
  std::vector<double> max_difference, max_value;

 private:
  const KeepingSink& reference_;
  std::size_t count_ = 0;
};

double seconds_since(std::chrono::steady_clock::time_point start) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
}

long peak_rss_kib() {
  rusage usage{};
  getrusage(RUSAGE_SELF, &usage);
  return usage.ru_maxrss;
}

}  // namespace

int main(int argc, char** argv) {
  double days = 140;
  double step_override = 0;
  for (int i = 1; i + 1 < argc; i += 2) {
    if (!std::strcmp(argv[i], "--days")) days = std::atof(argv[i + 1]);
    else if (!std::strcmp(argv[i], "--step")) step_override = std::atof(argv[i + 1]);
  }
  const auto preset = server::PresetCatalog::built_in().find("s0-law17-140day");
  if (!preset) {
    std::fprintf(stderr, "preset s0-law17-140day is not built in\n");
    return 1;
  }
  v1::JobSpec spec = preset->spec();
  spec.set_duration_s(days * 86400.0);
  if (step_override > 0) spec.mutable_attitude()->set_step_s(step_override);
  const double step = spec.attitude().has_step_s() ? spec.attitude().step_s() : 2.0;
  if (const auto errors = server::validate_spec(spec, {}); !errors.empty()) {
    std::fprintf(stderr, "invalid spec: %s\n", server::describe_errors(errors).c_str());
    return 1;
  }

  NoControl control;
  v1::JobSpec reference_spec = spec;
  reference_spec.mutable_attitude()->set_step_s(step / 2);
  KeepingSink reference;
  auto start = std::chrono::steady_clock::now();
  server::run_spec(reference_spec, reference, control);
  const double reference_s = seconds_since(start);
  const long rss_before_kib = peak_rss_kib();

  ComparingSink run(reference);
  start = std::chrono::steady_clock::now();
  const scenario::RunOutcome outcome = server::run_spec(spec, run, control);
  const double run_s = seconds_since(start);

  std::printf("s0-law17-140day over %.1f days, RK4 step %.3g s (reference %.3g s)\n", days, step, step / 2);
  std::printf("wall time: %.2f s (reference run %.2f s, ratio %.2f)\n", run_s, reference_s, run_s / reference_s);
  std::printf("peak RSS: %.1f MiB (after the reference run, which keeps %zu samples: %.1f MiB)\n",
              peak_rss_kib() / 1024.0, reference.rows.size(), rss_before_kib / 1024.0);
  std::printf("step-halving differences (max over all samples):\n");
  for (std::size_t i = 0; i < reference.columns.size(); ++i) {
    std::printf("  %-8s %-6s max |x| %-11.4g max |x(h) - x(h/2)| %.3g\n", reference.columns[i].name.c_str(),
                reference.columns[i].unit.c_str(), run.max_value[i], run.max_difference[i]);
  }
  for (const auto& m : outcome.summary) std::printf("  summary %s = %.6g %s\n", m.name.c_str(), m.value, m.unit.c_str());
  return 0;
}
