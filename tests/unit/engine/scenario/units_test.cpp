#include "engine/scenario/units.h"

#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstring>
#include <random>
#include <thread>

#include <gtest/gtest.h>

#include "engine/scenario/inspection_scenario.h"

namespace orbitlab::scenario {
namespace {

using In = InspectionScenarioInput;

// Everything a run hands its sink, doubles compared bit for bit (NaN included).
struct Recorder : SampleSink {
  std::string abscissa;
  std::vector<std::string> columns;
  std::vector<double> t;
  std::vector<std::vector<double>> rows;
  void on_abscissa(const ColumnInfo& a) override { abscissa = a.name; }
  void on_columns(const std::vector<ColumnInfo>& c) override {
    for (const auto& column : c) columns.push_back(column.name);
  }
  void on_sample(double time, std::span<const double> v) override {
    t.push_back(time);
    rows.emplace_back(v.begin(), v.end());
  }
};

bool same_bits(const std::vector<double>& a, const std::vector<double>& b) {
  return a.size() == b.size() && std::memcmp(a.data(), b.data(), a.size() * sizeof(double)) == 0;
}

void expect_same(const Recorder& a, const RunOutcome& out_a, const Recorder& b, const RunOutcome& out_b) {
  EXPECT_EQ(a.abscissa, b.abscissa);
  EXPECT_EQ(a.columns, b.columns);
  EXPECT_TRUE(same_bits(a.t, b.t));
  ASSERT_EQ(a.rows.size(), b.rows.size());
  for (std::size_t k = 0; k < a.rows.size(); ++k) EXPECT_TRUE(same_bits(a.rows[k], b.rows[k])) << "row " << k;
  ASSERT_EQ(out_a.summary.size(), out_b.summary.size());
  for (std::size_t k = 0; k < out_a.summary.size(); ++k) {
    EXPECT_EQ(out_a.summary[k].name, out_b.summary[k].name);
    EXPECT_TRUE(same_bits({out_a.summary[k].value}, {out_b.summary[k].value})) << out_a.summary[k].name;
  }
}

struct Sequential : RunControl {
  bool stop_requested() const override { return false; }
  void on_progress(double f) override { progress.push_back(f); }
  std::vector<double> progress;
};

// Runs a batch's tasks last first, on two threads: completion order differs from unit order.
struct Reversed : Sequential {
  void parallel_for(int count, const std::function<void(int)>& task) override {
    std::atomic<int> next{count - 1};
    auto worker = [&] {
      for (int k = next--; k >= 0; k = next--) task(k);
    };
    std::thread other(worker);
    worker();
    other.join();
  }
};

// The units of a plan run in a shuffled order by separately built plans (as on several
// machines), then merged by one more: the same samples and summary as the in-process run.
void expect_units_independent_of_order_and_process(const In& in, const JobTiming& timing) {
  ASSERT_TRUE(validate_inspection_scenario(in, timing, {}).empty());
  Recorder reference;
  Sequential control;
  const RunOutcome expected = run_inspection_scenario(in, timing, reference, control);
  ASSERT_EQ(expected.status, RunStatus::kCompleted);

  const auto planner = plan_inspection_units(in, timing);
  ASSERT_NE(planner, nullptr);
  const int count = planner->unit_count();
  std::vector<int> order(static_cast<std::size_t>(count));
  for (int k = 0; k < count; ++k) order[static_cast<std::size_t>(k)] = k;
  std::shuffle(order.begin(), order.end(), std::mt19937(7));
  std::vector<UnitOutput> outputs(static_cast<std::size_t>(count));
  const std::function<bool()> never = [] { return false; };
  for (int unit : order) outputs[static_cast<std::size_t>(unit)] = plan_inspection_units(in, timing)->run_unit(unit, never);

  const auto merger = plan_inspection_units(in, timing);
  Recorder merged;
  merger->begin(merged);
  for (const UnitOutput& o : outputs) {
    for (const UnitRow& row : o.rows) merged.on_sample(row.abscissa, row.values);
  }
  const RunOutcome out = merger->merge(outputs, merged);
  expect_same(reference, expected, merged, out);

  Recorder reversed;
  Reversed threads;
  expect_same(reference, expected, reversed, run_inspection_scenario(in, timing, reversed, threads));
  EXPECT_EQ(threads.progress.back(), 1.0);
  EXPECT_TRUE(std::is_sorted(threads.progress.begin(), threads.progress.end()));
}

TEST(Units, RangesCoverEveryItemOnce) {
  const UnitRanges r{21, 8};
  EXPECT_EQ(r.units(), 3);
  EXPECT_EQ(r.first(2), 16);
  EXPECT_EQ(r.size(2), 5);
  EXPECT_EQ((UnitRanges{0, 8}.units()), 0);
}

TEST(Units, ParallelBatchesStopsWhenAskedAndReportsProgress) {
  struct StopAfter : Sequential {
    mutable int polls = 0;
    int limit = 0;
    bool stop_requested() const override { return ++polls > limit; }
  } control;
  control.limit = 1000;
  std::vector<int> seen, done;
  EXPECT_TRUE(parallel_batches(10, 4, control, [&](int k, const std::function<bool()>&) { seen.push_back(k); },
                               [&](int d) { done.push_back(d); }));
  EXPECT_EQ(seen.size(), 10u);
  EXPECT_EQ(done, (std::vector<int>{4, 8, 10}));
  control.polls = 0;
  control.limit = 3;
  seen.clear();
  EXPECT_FALSE(parallel_batches(100, 4, control, [&](int k, const std::function<bool()>&) { seen.push_back(k); }));
  EXPECT_LT(seen.size(), 100u);
}

In monte_carlo() {
  In in;
  auto& trials = in.mode.emplace<In::MonteCarlo>();
  in.target.critical_argument = 1;
  trials.runs = 19;  // not a multiple of the unit size
  in.seed = 3;
  In::MonteCarlo::Cycle a, b;
  a.label = "position";
  a.sigma_position_m = {10, 10, 0};
  b.label = "velocity";
  b.sigma_velocity_m_s = {0.01};
  trials.cycles = {a, b};
  return in;
}

TEST(Units, MonteCarlo) { expect_units_independent_of_order_and_process(monte_carlo(), {2 * 86400.0, 0}); }

TEST(Units, ThetaScanWithAndWithoutTheMoon) {
  In in;
  auto& theta_scan = in.mode.emplace<In::ThetaScan>();
  in.flight.moon = true;
  theta_scan.with_and_without_moon = true;
  theta_scan.start_deg = 0;
  theta_scan.step_deg = 30;
  theta_scan.end_deg = 330;
  expect_units_independent_of_order_and_process(in, {86400.0, 0});
}

// The scan's end defaults to 360 - step in the engine (the server no longer restates it).
TEST(Units, ThetaScanEndsOneStepShortOfTheFullCircleByDefault) {
  In in;
  auto& theta_scan = in.mode.emplace<In::ThetaScan>();
  theta_scan.step_deg = 90;
  Recorder rec;
  Sequential control;
  run_inspection_scenario(in, {3600.0, 0}, rec, control);
  EXPECT_EQ(rec.t, (std::vector<double>{0, 90, 180, 270}));
}

TEST(Units, ErrorSweep) {
  In in;
  auto& error_sweep = in.mode.emplace<In::ErrorSweep>();
  error_sweep.quantity = In::ErrorSweep::Quantity::kYDot0;
  error_sweep.errors = {0, 0.001, 0.002, 0.005, 0.01};
  expect_units_independent_of_order_and_process(in, {86400.0, 0});
}

TEST(Units, SizeScanAndDesignTable) {
  In scan;
  auto& size_scan = scan.mode.emplace<In::SizeScan>();
  size_scan.step_deg = 10;
  size_scan.end_deg = 350;
  size_scan.positions_m = {5000, 0, 0, 0, 2000, 0};
  expect_units_independent_of_order_and_process(scan, {0, 0});
  In table;
  auto& design_table = table.mode.emplace<In::DesignTable>();
  for (int k = 1; k <= 20; ++k) design_table.x0_m.push_back(500.0 * k);
  design_table.perigee_altitudes_km = {300, 500};
  design_table.eccentricities = {0, 0.1};
  expect_units_independent_of_order_and_process(table, {0, 0});
}

TEST(Units, PerturbationSweep) {
  In in;
  auto& perturbation_sweep = in.mode.emplace<In::PerturbationSweep>();
  perturbation_sweep.altitudes_km = {300, 500, 700};
  perturbation_sweep.x0_m = {1000, 5000};
  perturbation_sweep.ballistic_differences_m2_kg = {0.01, 0.1};
  expect_units_independent_of_order_and_process(in, {86400.0, 0});
}

TEST(Units, ContinuousControlCasesAndNavigationRuns) {
  In in;
  auto& campaign = in.mode.emplace<In::ContinuousControl>();
  in.target.perigee_altitude_km = 400;
  In::ControlCase lqr;
  lqr.label = "lqr";
  lqr.control.density_kg_m3 = 6e-12;
  lqr.control.resolve_count = 5;
  lqr.control.horizon_s = 1000;
  lqr.control.navigation_runs = 130;  // two units of runs, the second partial
  In::ControlCase short_case = lqr;
  short_case.label = "short";
  short_case.control.horizon_s = 500;
  short_case.control.navigation_runs = 0;
  campaign.cases = {lqr, short_case};
  in.seed = 5;
  expect_units_independent_of_order_and_process(in, {0, 50});
}

TEST(Units, ImpulseMaintenanceCasesAndMissions) {
  In in;
  auto& campaign = in.mode.emplace<In::ImpulseMaintenance>();
  In::MaintenanceCase best;
  best.label = "best";
  best.maintenance.max_impulses = 2;
  best.maintenance.runs = 25;  // two units of missions
  In::MaintenanceCase fixed = best;
  fixed.label = "fixed";
  fixed.maintenance.point = 2;
  fixed.maintenance.runs = 0;
  campaign.cases = {best, fixed};
  in.seed = 11;
  expect_units_independent_of_order_and_process(in, {2 * 86400.0, 600});
}

// The columns a run declares, nothing else.
struct Structure : SampleSink {
  std::vector<ColumnInfo> columns;
  void on_columns(const std::vector<ColumnInfo>& c) override { columns = c; }
  void on_sample(double, std::span<const double>) override {}
};

// Columns and metrics of a case or cycle name it and their quantity; enumerations say their value.
TEST(Units, ResultsSayTheirStructure) {
  In in;
  auto& campaign = in.mode.emplace<In::ImpulseMaintenance>();
  In::MaintenanceCase best;
  best.label = "best";
  best.maintenance.max_impulses = 1;
  In::MaintenanceCase other = best;
  other.label = "other";
  campaign.cases = {best, other};
  Structure sink;
  Sequential control;
  const RunOutcome out = run_inspection_scenario(in, {86400.0, 600}, sink, control);
  ASSERT_EQ(sink.columns.size(), 12u);
  EXPECT_EQ(sink.columns[6].name, "x_other");
  EXPECT_EQ(sink.columns[6].group, "other");
  EXPECT_EQ(sink.columns[6].quantity, "x");
  const auto ended = std::find_if(out.summary.begin(), out.summary.end(), [](const SummaryMetric& m) { return m.name == "ended_by_best"; });
  ASSERT_NE(ended, out.summary.end());
  EXPECT_EQ(ended->group, "best");
  EXPECT_EQ(ended->quantity, "ended_by");
  EXPECT_FALSE(ended->value_name.empty());
  for (const SummaryMetric& m : out.summary) EXPECT_FALSE(m.group.empty()) << m.name;

  Structure mc;
  run_inspection_scenario(monte_carlo(), {86400.0, 0}, mc, control);
  EXPECT_EQ(mc.columns[9].group, "velocity");
  EXPECT_EQ(mc.columns[9].quantity, "t_star");
}

// A Monte Carlo statistic that takes in a trial stopped by the cap is a lower bound, the rest
// numbers; F(t*) is a series placed at its durations; a design table's block is an orbit.
TEST(Units, CappedStatisticsAreLowerBoundsAndDistributionPointsArePlaced) {
  Structure sink;
  Sequential control;
  const RunOutcome out = run_inspection_scenario(monte_carlo(), {0.5 * 86400.0, 0}, sink, control);
  const auto find = [&out](const std::string& name) {
    const auto it = std::find_if(out.summary.begin(), out.summary.end(), [&name](const SummaryMetric& m) { return m.name == name; });
    if (it == out.summary.end()) throw std::out_of_range(name);
    return *it;
  };
  int capped_cycles = 0;
  for (const char* cycle : {"position", "velocity"}) {
    const std::string l = std::string("_") + cycle;
    const bool capped = find("t_star_reached_fraction" + l).value < 1;
    capped_cycles += capped;
    EXPECT_EQ(find("t_star_max" + l).kind, capped ? SummaryMetric::Kind::kLowerBound : SummaryMetric::Kind::kNumber) << cycle;
    EXPECT_EQ(find("t_star_mean" + l).kind, find("t_star_max" + l).kind) << cycle;
    EXPECT_EQ(find("t_star_sd" + l).kind, SummaryMetric::Kind::kNumber) << cycle;
    // Below the shortest capped t*, a quantile is a number.
    const SummaryMetric min = find("t_star_min" + l);
    EXPECT_EQ(min.kind == SummaryMetric::Kind::kLowerBound, capped && min.value >= 0.5 - 1e-9) << cycle;
    std::vector<double> at;
    for (const SummaryMetric& m : out.summary) {
      if (m.series == "t_star_cdf" && m.group == cycle) {
        EXPECT_EQ(m.index, static_cast<int>(at.size()));
        EXPECT_EQ(m.at_unit, "days");
        at.push_back(m.at.value_or(-1));
      }
    }
    EXPECT_EQ(at, (std::vector<double>{0.25, 0.5, 1, 2, 5, 10})) << cycle;
  }
  EXPECT_GT(capped_cycles, 0) << "half a day should cut some trials short";

  In table;
  auto& design_table = table.mode.emplace<In::DesignTable>();
  design_table.x0_m = {1000, 2000};
  design_table.perigee_altitudes_km = {500};
  design_table.eccentricities = {0, 0.01};
  Structure columns;
  run_inspection_scenario(table, {0, 0}, columns, control);
  ASSERT_EQ(columns.columns.size(), 6u);
  EXPECT_EQ(columns.columns[3].name, "y_dot0_h500km_e0.01");
  EXPECT_EQ(columns.columns[3].group, "h500km_e0.01");
  EXPECT_EQ(columns.columns[4].quantity, "y_dot0_hill");
}

TEST(Units, StreamingModesHaveNoUnits) {
  In in;
  in.mode = In::Passive{};
  EXPECT_EQ(plan_inspection_units(in, {3600, 60}), nullptr);
  In bad = monte_carlo();
  std::get<In::MonteCarlo>(bad.mode).runs = 0;
  EXPECT_THROW(plan_inspection_units(bad, {86400, 0}), std::invalid_argument);
}

}  // namespace
}  // namespace orbitlab::scenario
