#include "engine/scenario/inspection_scenario.h"

#include <cmath>
#include <functional>
#include <thread>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "engine/core/constants.h"
#include "engine/relative/inspection.h"

namespace orbitlab::scenario {
namespace {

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

double summary(const RunOutcome& out, const std::string& name) {
  for (const auto& m : out.summary) {
    if (m.name == name) return m.value;
  }
  ADD_FAILURE() << "no summary metric " << name;
  return NAN;
}

// The design table: one row per x0 (the abscissa), three columns per (altitude, e) block, the
// same numbers as the engine's (2.8) and (2.9).
TEST(InspectionScenario, DesignTableRowsAreTheEngineFormulas) {
  In in;
  in.mode = In::Mode::kDesignTable;
  in.table_x0_m = {250, 5000};
  in.table_perigee_altitudes_km = {500, 1000};
  in.table_eccentricities = {0, 0.02};
  ASSERT_TRUE(validate_inspection_scenario(in, {}, {}).empty());
  Recorder rec;
  Control control;
  run_inspection_scenario(in, {}, rec, control);
  ASSERT_TRUE(rec.abscissa.has_value());
  EXPECT_EQ(rec.abscissa->name, "x0");
  EXPECT_EQ(rec.t, (std::vector<double>{250, 5000}));
  ASSERT_EQ(rec.columns.size(), 12u);
  EXPECT_EQ(rec.columns[3].name, "y_dot0_h1000km_e0");
  EXPECT_EQ(rec.columns[6].name, "y_dot0_h500km_e0.02");
  relative::TargetOrbit o;
  o.perigee_altitude_m = 1000e3;
  const relative::TargetPolar p = relative::target_polar(o, relative::kS1EarthMu_m3_s2);
  const Eigen::Vector3d rho(5000, 0, 0);
  EXPECT_DOUBLE_EQ(rec.rows[1][3], relative::energy_matched_velocity(p, rho, 0, relative::kS1EarthMu_m3_s2).y());
  EXPECT_DOUBLE_EQ(rec.rows[1][4], relative::hill_velocity(p, rho).y());
  EXPECT_DOUBLE_EQ(rec.rows[1][5], std::abs(rec.rows[1][3] - rec.rows[1][4]));
}

// Design: a closed trajectory over one period, its sizes and equal energies in the summary.
TEST(InspectionScenario, DesignGivesAClosedTrajectoryAndItsSizes) {
  In in;
  in.mode = In::Mode::kDesign;
  in.perigee_altitude_km = 500;
  in.step_s = 1;
  Recorder rec;
  Control control;
  const double period = 2 * constants::kPi * std::sqrt(std::pow(6871e3, 3) / relative::kS1EarthMu_m3_s2);
  const RunOutcome out = run_inspection_scenario(in, {period, 60}, rec, control);
  EXPECT_FALSE(rec.abscissa.has_value());
  EXPECT_EQ(rec.columns.front().name, "x");
  EXPECT_LT(summary(out, "closure_after_one_period"), 0.05);
  EXPECT_NEAR(summary(out, "rho_max"), 10000, 5);
  EXPECT_NEAR(summary(out, "rho_min"), 5000, 1);
  EXPECT_NEAR(summary(out, "inspector_energy"), summary(out, "target_energy"), 1e-6);
  EXPECT_NEAR(summary(out, "y_dot0"), -11.0831, 1e-4);
  EXPECT_NEAR(rec.rows.back()[0], 5000, 0.05);  // back at x0 after the period
}

// Passive flight at theta_0*_1 keeps (1.5) over 10 days; the samples carry the deformation.
TEST(InspectionScenario, PassiveFlightAtTheCriticalArgumentHolds) {
  In in;
  in.mode = In::Mode::kPassive;
  in.critical_argument = 1;
  Recorder rec;
  Control control;
  const RunOutcome out = run_inspection_scenario(in, {10 * 86400.0, 3600}, rec, control);
  ASSERT_EQ(out.status, RunStatus::kCompleted);
  EXPECT_EQ(rec.rows.size(), 241u);
  ASSERT_EQ(rec.columns[7].name, "deformation");
  ASSERT_EQ(rec.columns[8].name, "x_nominal");
  EXPECT_NEAR(summary(out, "theta0"), 47.5, 0.05);
  EXPECT_EQ(summary(out, "t_star_reached"), 0.0);
  EXPECT_LT(rec.rows.back()[7], 0.05);
  // The nominal (1.1) trajectory beside it stays on its 5 x 10 km ellipse.
  for (const auto& row : rec.rows) {
    const double d = std::hypot(row[8], row[9], row[10]);
    EXPECT_GT(d, 4999);
    EXPECT_LT(d, 10001);
  }
  EXPECT_DOUBLE_EQ(control.progress, 1.0);
}

// The scan: theta_0 is the abscissa, one row per theta_0, both Moon variants when asked; the
// cancel stops it.
TEST(InspectionScenario, ThetaScanSamplesByThetaAndCancels) {
  In in;
  in.mode = In::Mode::kThetaScan;
  in.scan_start_deg = 40;
  in.scan_end_deg = 50;
  in.scan_step_deg = 7.5;
  in.scan_with_and_without_moon = true;
  const JobTiming timing{2 * 86400.0, 0};
  ASSERT_TRUE(validate_inspection_scenario(in, timing, {}).empty());
  Recorder rec;
  Control control;
  const RunOutcome out = run_inspection_scenario(in, timing, rec, control);
  ASSERT_EQ(rec.abscissa->name, "theta0");
  EXPECT_EQ(rec.t, (std::vector<double>{40, 47.5}));
  ASSERT_EQ(rec.columns.size(), 4u);
  EXPECT_EQ(rec.rows[1][1], 0.0);    // at 47.5 deg (1.5) holds for the 2 days of the cap
  EXPECT_EQ(rec.rows[1][0], 2.0);    // t* reported as the cap
  EXPECT_EQ(summary(out, "best_theta0"), 47.5);

  Control stop;
  stop.stop_after = 3;
  EXPECT_EQ(run_inspection_scenario(in, timing, rec, stop).status, RunStatus::kCancelled);
}

// Monte Carlo: one row per trial with the errors drawn, the statistics and F(t*) in the summary,
// trials computed through parallel_for (here on two threads) identical to serial ones, and a
// cancel that stops between trials.
struct TwoThreads : Control {
  void parallel_for(int count, const std::function<void(int)>& task) override {
    std::thread other([&] { for (int k = 1; k < count; k += 2) task(k); });
    for (int k = 0; k < count; k += 2) task(k);
    other.join();
  }
};

TEST(InspectionScenario, MonteCarloTrialsAreTheSameOnAnyNumberOfThreadsAndCancel) {
  In in;
  in.mode = In::Mode::kMonteCarlo;
  in.critical_argument = 1;
  in.runs = 30;
  in.seed = 9;
  In::Cycle cycle;
  cycle.label = "position";
  cycle.sigma_position_m = {10, 10, 0};
  in.cycles = {cycle};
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
  int below = 0;
  for (const auto& row : serial.rows) below += row[0] < width;
  EXPECT_EQ(summary(out, "t_star_histogram_0_position"), below);
  // Trial 17 alone (first_run) is the 18th row of the 30.
  In one = in;
  one.runs = 1;
  one.first_run = 17;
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
  in.mode = In::Mode::kErrorSweep;
  in.critical_argument = 1;
  in.sweep_quantity = In::SweepQuantity::kX0;
  in.sweep_errors = {0, 10, 40};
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
  in.sweep_errors = {1e9};
  EXPECT_FALSE(validate_inspection_scenario(in, timing, {}).empty());
}

// Figs 2.12-2.13: one row per altitude; the columns name each disturbance and its size; a given
// density is used as given (drag scales with it), and the inputs are checked.
TEST(InspectionScenario, PerturbationSweepGivesAccelerationsAndTStarPerAltitude) {
  In in;
  in.mode = In::Mode::kPerturbationSweep;
  in.initial_position_m = {500, 0, 0};
  in.step_s = 20;
  in.sweep_altitudes_km = {300, 900};
  in.sweep_x0_m = {500};
  in.ballistic_differences_m2_kg = {0.003};
  const JobTiming timing{2 * 86400.0, 0};
  ASSERT_TRUE(validate_inspection_scenario(in, timing, {}).empty());
  Recorder rec;
  Control control;
  const RunOutcome out = run_inspection_scenario(in, timing, rec, control);
  EXPECT_EQ(rec.abscissa->name, "altitude");
  std::vector<std::string> names;
  for (const auto& c : rec.columns) names.push_back(c.name);
  EXPECT_EQ(names, (std::vector<std::string>{"density", "accel_j2_a1km", "accel_moon", "accel_drag_dsigma0.003",
                                             "t_star_j2_a1km", "t_star_moon", "t_star_drag_dsigma0.003"}));
  EXPECT_EQ(rec.t, (std::vector<double>{300, 900}));
  EXPECT_DOUBLE_EQ(rec.rows[0][0], 2.418e-11);  // Vallado's 300 km base density
  EXPECT_DOUBLE_EQ(rec.rows[1][5], 2.0);        // the Moon keeps (1.5) to the 2-day cap
  EXPECT_GT(summary(out, "drag_j2_crossover_dsigma0.003"), 300);
  EXPECT_LT(summary(out, "drag_j2_crossover_dsigma0.003"), 900);

  in.drag_density_kg_m3 = {2 * 2.418e-11, 0};
  Recorder given;
  run_inspection_scenario(in, timing, given, control);
  EXPECT_NEAR(given.rows[0][3] / rec.rows[0][3], 2.0, 1e-12);
  EXPECT_EQ(given.rows[1][3], 0.0);
  EXPECT_EQ(given.rows[1][6], 2.0);  // no drag: the cap

  const auto has = [](const std::string& path) { return Contains(Field(&FieldError::path, path)); };
  in.drag_density_kg_m3 = {1e-12};
  in.sweep_altitudes_km = {900, 300};
  in.ballistic_differences_m2_kg = {-1};
  const auto errors = validate_inspection_scenario(in, {86400, 60}, {});
  EXPECT_THAT(errors, has("inspection.drag_density_kg_m3"));
  EXPECT_THAT(errors, has("inspection.sweep_altitudes_km"));
  EXPECT_THAT(errors, has("inspection.ballistic_differences_m2_kg"));
  EXPECT_THAT(errors, has("sample_interval_s"));
}

// Figs 2.1-2.11: a family names its members by what its lists vary; a size scan has one
// rho_max/rho_min pair per start; several starts need designed velocities.
TEST(InspectionScenario, DesignFamilyAndSizeScanNameTheirMembers) {
  In family;
  family.mode = In::Mode::kDesignFamily;
  family.positions_m = {1000, 0, 0, 0, 2000, 0};
  family.family_eccentricities = {0, 0.1};
  const JobTiming timing{600, 60};
  ASSERT_TRUE(validate_inspection_scenario(family, timing, {}).empty());
  Recorder rec;
  Control control;
  const RunOutcome out = run_inspection_scenario(family, timing, rec, control);
  ASSERT_EQ(rec.columns.size(), 12u);
  EXPECT_EQ(rec.columns[0].name, "x_e0_x1km");
  EXPECT_EQ(rec.columns[4].name, "y_e0_y2km");
  EXPECT_EQ(rec.columns[9].name, "x_e0.1_y2km");
  EXPECT_EQ(rec.rows.front()[0], 1000.0);  // t = 0: the start itself
  EXPECT_NEAR(summary(out, "rho_min_e0_x1km"), 1000, 1);
  EXPECT_EQ(rec.t.size(), 11u);

  In scan;
  scan.mode = In::Mode::kSizeScan;
  scan.positions_m = {1000, 0, 0};
  scan.scan_step_deg = 90;
  scan.scan_end_deg = 270;
  ASSERT_TRUE(validate_inspection_scenario(scan, {}, {}).empty());
  Recorder sizes;
  run_inspection_scenario(scan, {}, sizes, control);
  EXPECT_EQ(sizes.abscissa->name, "theta0");
  EXPECT_EQ(sizes.t, (std::vector<double>{0, 90, 180, 270}));
  EXPECT_NEAR(sizes.rows[0][0], 2000, 2);  // rho_max_x1km, circular: the 2:1 ellipse
  EXPECT_NEAR(sizes.rows[0][1], 1000, 1);

  const auto has = [](const std::string& path) { return Contains(Field(&FieldError::path, path)); };
  scan.positions_m = {1000, 0};
  scan.family_eccentricities = {0.1};
  EXPECT_THAT(validate_inspection_scenario(scan, timing, {}),
              AllOf(has("inspection.positions_m"), has("inspection.family_eccentricities"), has("duration_s")));
  family.velocity = In::Velocity::kGiven;
  family.initial_velocity_m_s = {0, 1, 0};
  family.positions_m = {0, 0, 0};
  EXPECT_THAT(validate_inspection_scenario(family, timing, {}), AllOf(has("inspection.velocity"), has("inspection.positions_m")));
}

// Chapter 4: cases side by side on one time axis (a shorter horizon leaves gaps), the tables'
// metrics per case in the summary, and the inputs checked per case.
TEST(InspectionScenario, ContinuousControlCasesShareTheTimeAxis) {
  In in;
  in.mode = In::Mode::kContinuousControl;
  in.perigee_altitude_km = 400;
  In::ControlCase lqr, sdre;
  lqr.label = "lqr";
  lqr.control.density_kg_m3 = 6e-12;
  lqr.control.resolve_count = 5;
  lqr.control.horizon_s = 2000;
  sdre = lqr;
  sdre.label = "sdre";
  sdre.control.law = relative::ControlLaw::kSdre;
  sdre.control.horizon_s = 1000;
  sdre.x0_m = 2000;
  in.control_cases = {lqr, sdre};
  const JobTiming timing{0, 100};
  ASSERT_TRUE(validate_inspection_scenario(in, timing, {}).empty());
  Recorder rec;
  Control control;
  const RunOutcome out = run_inspection_scenario(in, timing, rec, control);
  ASSERT_EQ(rec.columns.size(), 24u);
  EXPECT_EQ(rec.columns[0].name, "x_lqr");
  EXPECT_EQ(rec.columns[12].name, "x_sdre");
  EXPECT_EQ(rec.columns[22].name, "u_x_sdre");
  EXPECT_EQ(rec.t.size(), 21u);  // 0..2000 s every 100 s: the longest horizon
  EXPECT_EQ(rec.rows[0][0], 5000.0);
  EXPECT_EQ(rec.rows[0][12], 2000.0);
  EXPECT_TRUE(std::isnan(rec.rows[15][12]));  // after the SDRE case's 1000 s
  EXPECT_FALSE(std::isnan(rec.rows[10][12]));
  EXPECT_EQ(summary(out, "resolves_lqr"), 5);
  EXPECT_DOUBLE_EQ(summary(out, "resolve_interval_sdre"), 200);
  EXPECT_GT(summary(out, "drag_accel_lqr"), 0);  // Δσ > 0: the inspector drifts ahead
  EXPECT_GT(summary(out, "delta_v_lqr"), 0);
  EXPECT_NEAR(summary(out, "energy_difference_proxy_lqr"), 2 * relative::kS1EarthMu_m3_s2 / std::pow(6771e3, 2) * summary(out, "dx_final_lqr"), 1e-9);

  const auto has = [](const std::string& path) { return Contains(Field(&FieldError::path, path)); };
  in.control_cases[1].label = "lqr";
  in.control_cases[0].control.thruster = "warp";
  in.eccentricity = 0.1;
  const auto errors = validate_inspection_scenario(in, timing, {});
  EXPECT_THAT(errors, AllOf(has("inspection.control_cases[1].label"), has("inspection.control_cases[0].control.thruster"),
                            has("inspection.target.eccentricity")));
  In::ControlCase unnamed;
  in.control_cases = {unnamed, unnamed};
  EXPECT_THAT(validate_inspection_scenario(in, {0, 0}, {}), AllOf(has("inspection.control_cases[0].label"), has("sample_interval_s")));
}

// Chapter 3: cases on one time axis with the ΔV used so far, the impulses in the summary.
TEST(InspectionScenario, ImpulseMaintenanceCasesShareTheTimeAxis) {
  In in;
  in.mode = In::Mode::kImpulseMaintenance;
  In::MaintenanceCase best, fixed;
  best.label = "best";
  best.maintenance.max_impulses = 2;
  fixed = best;
  fixed.label = "fixed";
  fixed.maintenance.point = 2;
  fixed.maintenance.max_impulses = 1;
  in.maintenance_cases = {best, fixed};
  const JobTiming timing{3 * 86400.0, 600};
  ASSERT_TRUE(validate_inspection_scenario(in, timing, {}).empty());
  Recorder rec;
  Control control;
  const RunOutcome out = run_inspection_scenario(in, timing, rec, control);
  ASSERT_EQ(rec.columns.size(), 12u);
  EXPECT_EQ(rec.columns[5].name, "delta_v_used_best");
  EXPECT_EQ(summary(out, "impulses_best"), 2);
  EXPECT_EQ(summary(out, "impulses_fixed"), 1);
  EXPECT_NEAR(summary(out, "impulse1_theta_fixed"), 180 - std::asin(1 / (std::sqrt(3.0) * std::sin(51.6 * constants::kDegToRad))) * constants::kRadToDeg, 1e-5);
  // The ΔV used steps up by each impulse and ends at the total.
  double last = 0;
  for (const auto& row : rec.rows) {
    if (std::isnan(row[5])) break;
    EXPECT_GE(row[5], last);
    last = row[5];
  }
  EXPECT_NEAR(last, summary(out, "delta_v_total_best"), 1e-12);
  EXPECT_GT(summary(out, "t_star_initial_best"), 0);

  const auto has = [](const std::string& path) { return Contains(Field(&FieldError::path, path)); };
  in.maintenance_cases[1].maintenance.point = 5;
  in.maintenance_cases[0].maintenance.fixed_magnitude_m_s = -1;
  in.inclination_deg = 20;
  EXPECT_THAT(validate_inspection_scenario(in, timing, {}),
              AllOf(has("inspection.maintenance_cases[1].point"), has("inspection.maintenance_cases[0].fixed_magnitude_m_s"),
                    has("inspection.target.inclination_deg")));
}

TEST(InspectionScenario, BadInputNamesTheField) {
  In in;
  in.mode = In::Mode::kThetaScan;
  in.inclination_deg = 20;
  in.critical_argument = 2;
  in.velocity = In::Velocity::kGiven;
  in.initial_position_m = {1, 2};
  const auto errors = validate_inspection_scenario(in, {86400, 60}, {});
  const auto has = [&](const std::string& path) { return Contains(Field(&FieldError::path, path)); };
  EXPECT_THAT(errors, has("inspection.target.critical_argument"));  // no theta_0* at i = 20 deg
  EXPECT_THAT(errors, has("inspection.initial_velocity_m_s"));
  EXPECT_THAT(errors, has("inspection.initial_position_m"));
  EXPECT_THAT(errors, has("sample_interval_s"));  // a scan samples theta_0
  In table;
  table.mode = In::Mode::kDesignTable;
  EXPECT_THAT(validate_inspection_scenario(table, {}, {}), has("inspection.table_x0_m"));
}

}  // namespace
}  // namespace orbitlab::scenario
