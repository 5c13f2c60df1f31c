// Tests of engine/scenario/inspection/monte_carlo.cpp: Monte Carlo trials and error sweeps.
#include "engine/core/constants.h"
#include "engine/relative/inspection.h"
#include "tests/unit/engine/scenario/inspection/test_support.h"

namespace orbitlab::scenario {
namespace {

using namespace inspection_test;

// Monte Carlo: one row per trial with the errors drawn, the statistics and F(t*) in the summary,
// trials computed through parallel_for (here on two threads) identical to serial ones, and a
// cancel that stops between trials.
TEST(InspectionScenario, MonteCarloTrialsAreTheSameOnAnyNumberOfThreadsAndCancel) {
  In in;
  auto& monte_carlo = in.mode.emplace<In::MonteCarlo>();
  in.target.critical_argument = 1;
  monte_carlo.runs = 30;
  in.seed = 9;
  In::MonteCarlo::Cycle cycle;
  cycle.label = "position";
  cycle.sigma_position_m = {10, 10, 0};
  monte_carlo.cycles = {cycle};
  const JobTiming timing{5 * 86400.0, 0};
  ASSERT_TRUE(validate_inspection_scenario(in, timing, {}).empty());
  Recorder serial, parallel;
  Control control;
  TwoThreads threads;
  const RunOutcome out = run_inspection_scenario(in, timing, serial, control);
  run_inspection_scenario(in, timing, parallel, threads);
  EXPECT_EQ(serial.rows, parallel.rows);
  EXPECT_EQ(serial.abscissa->name, "run");
  ASSERT_EQ(serial.rows.size(), 30u);
  EXPECT_EQ(serial.columns[0].name, "t_star_position");
  const double f1 = summary(out, "t_star_cdf_1d_position");
  EXPECT_GE(summary(out, "t_star_cdf_2d_position"), f1);
  EXPECT_LE(summary(out, "t_star_median_position"), summary(out, "t_star_p95_position"));
  // The stored histogram: 20 bins of max/20 holding every trial, the largest in the last bin.
  const double width = summary(out, "t_star_histogram_bin_width_position");
  EXPECT_DOUBLE_EQ(20 * width, summary(out, "t_star_max_position"));
  double trials = 0;
  for (int b = 0; b < 20; ++b) trials += summary(out, "t_star_histogram_" + std::to_string(b) + "_position");
  EXPECT_EQ(trials, 30);
  EXPECT_GE(summary(out, "t_star_histogram_19_position"), 1);
  // The bins say they are one list, and their place in it, without decoding names.
  for (const SummaryMetric& m : out.summary) {
    if (m.name.rfind("t_star_histogram_", 0) != 0 || m.name.find("bin_width") != std::string::npos) continue;
    EXPECT_EQ(m.series, "t_star_histogram") << m.name;
    ASSERT_TRUE(m.index.has_value()) << m.name;
    EXPECT_EQ(m.name, "t_star_histogram_" + std::to_string(*m.index) + "_position");
    EXPECT_EQ(m.group, "position");
  }
  int below = 0;
  for (const auto& row : serial.rows) below += row[0] < width;
  EXPECT_EQ(summary(out, "t_star_histogram_0_position"), below);
  // Trial 17 alone (first_run) is the 18th row of the 30.
  In one = in;
  auto& first_trial = std::get<In::MonteCarlo>(one.mode);
  first_trial.runs = 1;
  first_trial.first_run = 17;
  Recorder single;
  run_inspection_scenario(one, timing, single, control);
  EXPECT_EQ(single.t, (std::vector<double>{17}));
  EXPECT_EQ(single.rows[0], serial.rows[17]);

  Control stop;
  stop.stop_after = 5;
  EXPECT_EQ(run_inspection_scenario(in, timing, serial, stop).status, RunStatus::kCancelled);
}


// Figs 2.17-2.19: one sample per error value; no error keeps (1.5) to the cap, a larger error
// shortens t*.
TEST(InspectionScenario, ErrorSweepGivesTStarPerError) {
  In in;
  auto& error_sweep = in.mode.emplace<In::ErrorSweep>();
  in.target.critical_argument = 1;
  error_sweep.quantity = In::ErrorSweep::Quantity::kX0;
  error_sweep.errors = {0, 10, 40};
  const JobTiming timing{3 * 86400.0, 0};
  ASSERT_TRUE(validate_inspection_scenario(in, timing, {}).empty());
  Recorder rec;
  Control control;
  run_inspection_scenario(in, timing, rec, control);
  EXPECT_EQ(rec.abscissa->name, "dx0");
  EXPECT_EQ(rec.t, (std::vector<double>{0, 10, 40}));
  EXPECT_EQ(rec.rows[0], (std::vector<double>{3.0, 0.0}));  // held to the 3-day cap
  EXPECT_EQ(rec.rows[1][1], 1.0);
  EXPECT_GT(rec.rows[1][0], rec.rows[2][0]);
  error_sweep.errors = {1e9};
  EXPECT_FALSE(validate_inspection_scenario(in, timing, {}).empty());
}


}  // namespace
}  // namespace orbitlab::scenario
