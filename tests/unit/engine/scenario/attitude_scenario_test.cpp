#include "engine/scenario/attitude_scenario.h"

#include <cmath>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "engine/core/constants.h"

namespace orbitlab::scenario {
namespace {

using ::testing::Contains;
using ::testing::Field;

struct Recorder : SampleSink {
  std::vector<ColumnInfo> columns;
  std::vector<std::vector<double>> rows;
  void on_columns(const std::vector<ColumnInfo>& c) override { columns = c; }
  void on_sample(double, std::span<const double> v) override { rows.emplace_back(v.begin(), v.end()); }
};
struct Control : RunControl {
  long stop_after = -1;
  mutable long polls = 0;
  bool stop_requested() const override { return stop_after >= 0 && ++polls > stop_after; }
  void on_progress(double) override {}
};

OrbitScenarioInput seed000_orbit() {
  OrbitScenarioInput o;
  o.perigee_altitude_km = 400;
  o.apogee_altitude_km = 450;
  o.inclination_deg = 63;
  o.raan_deg = 164;
  o.arg_perigee_deg = 53.5;
  o.epoch_utc = "2007-09-21T09:10:34Z";
  o.gravity = OrbitGravity::kSphericalHarmonics;
  DragInput drag;
  drag.cd_area_over_mass_m2_kg = 1.81e-3;
  o.drag = drag;
  return o;
}

// The simplified model under law 17 from rate errors returns to (7) and the samples carry the
// columns the dashboard plots.
TEST(AttitudeScenario, SimplifiedLaw17Settles) {
  AttitudeScenarioInput in;
  in.model = AttitudeScenarioInput::Model::kSimplified;
  in.law = AttitudeScenarioInput::Law::kLaw17;
  in.orbit_rate_rad_s = 1.125e-3;
  const double w0_deg = 1.125e-3 * constants::kRadToDeg;
  in.initial_rates_deg_s = {0.01, w0_deg + 0.01, 0.01};
  Recorder rec;
  Control control;
  const RunOutcome out = run_attitude_scenario(in, {86400, 600}, rec, control);
  ASSERT_EQ(out.status, RunStatus::kCompleted);
  ASSERT_EQ(rec.columns.front().name, "gamma");
  EXPECT_EQ(rec.rows.size(), 145u);
  EXPECT_LT(std::abs(rec.rows.back()[0]), 1e-6);  // gamma, deg
  EXPECT_LT(rec.rows.back()[9], 1e-4);            // |H|, N m s
}

// On the full model a wheel momentum limit caps |h_i| (law 15 accumulates hundreds of N m s
// in 8 days without it).
TEST(AttitudeScenario, WheelMomentumLimitIsRespected) {
  AttitudeScenarioInput in;
  in.orbit = seed000_orbit();
  in.law = AttitudeScenarioInput::Law::kLaw15;
  in.initial_rates_deg_s = {0.01, 0.0645 + 0.01, 0.01};
  in.max_wheel_momentum_n_m_s = 5.0;
  Recorder rec;
  Control control;
  run_attitude_scenario(in, {6 * 3600, 60}, rec, control);
  double largest = 0;
  for (const auto& row : rec.rows) {
    for (int axis = 6; axis <= 8; ++axis) {
      EXPECT_LT(std::abs(row[axis]), 5.0 + 0.05);
      largest = std::max(largest, std::abs(row[axis]));
    }
  }
  EXPECT_GT(largest, 4.9);  // the limit was reached, so the cap was exercised
}

// The full model's drag and aerodynamic torque read the orbit's atmosphere: under law 15 the
// wheels store the torques' integral, so NRLMSISE-00 in place of GOST moves the stored momentum
// (the aerodynamic share) but, with densities within ~10 % of each other at 400-450 km, not by much.
TEST(AttitudeScenario, FullModelFeelsTheNrlmsise00Atmosphere) {
  AttitudeScenarioInput in;
  in.orbit = seed000_orbit();
  in.law = AttitudeScenarioInput::Law::kLaw15;
  in.initial_rates_deg_s = {0.01, 0.0645 + 0.01, 0.01};
  const auto final_momentum = [&](environment::AtmosphereKind kind) {
    AttitudeScenarioInput copy = in;
    copy.orbit->drag->atmosphere = kind;
    Recorder rec;
    Control control;
    EXPECT_EQ(run_attitude_scenario(copy, {3 * 3600, 600}, rec, control).status, RunStatus::kCompleted);
    return rec.rows.back()[9];  // h_norm, N m s
  };
  const double gost = final_momentum(environment::AtmosphereKind::kGost2004);
  const double msis = final_momentum(environment::AtmosphereKind::kNrlmsise00);
  EXPECT_NE(msis, gost);
  EXPECT_NEAR(msis / gost, 1.0, 0.5);
}

TEST(AttitudeScenario, CancelsAndValidates) {
  AttitudeScenarioInput in;
  in.orbit = seed000_orbit();
  in.law = AttitudeScenarioInput::Law::kLaw17;
  Recorder rec;
  Control control;
  control.stop_after = 10;
  EXPECT_EQ(run_attitude_scenario(in, {86400, 60}, rec, control).status, RunStatus::kCancelled);

  const auto path_is = [](const std::string& p) { return Field(&FieldError::path, p); };
  AttitudeScenarioInput bad;
  EXPECT_THAT(validate_attitude_scenario(bad, {60, 10}, {}), Contains(path_is("attitude.orbit")));
  bad.model = AttitudeScenarioInput::Model::kSimplified;
  bad.law = AttitudeScenarioInput::Law::kLaw11;
  EXPECT_THAT(validate_attitude_scenario(bad, {60, 10}, {}), Contains(path_is("attitude.law")));
  EXPECT_THAT(validate_attitude_scenario(bad, {60, 10}, {}), Contains(path_is("attitude.orbit_rate_rad_s")));
  AttitudeScenarioInput steep;
  steep.orbit = seed000_orbit();
  steep.initial_angles_deg = {0, 0, 90};
  steep.step_s = 60;
  steep.orbit->perigee_altitude_km = -3;
  const auto errors = validate_attitude_scenario(steep, {60, 10}, {});
  EXPECT_THAT(errors, Contains(path_is("attitude.initial_angles_deg")));
  EXPECT_THAT(errors, Contains(path_is("attitude.step_s")));
  EXPECT_THAT(errors, Contains(path_is("attitude.orbit.perigee_altitude_km")));
}

// Multi-rate (orbit.integrator RKF78: the orbit on its own adaptive step, the attitude on RK4)
// against S0's single coupled RK4 at the same step, over two days of law 17: both carry the
// same RK4 error of the attitude, so they differ by far less than the coupled run's own
// step-halving difference (the accuracy it reported; measured: 1/6 to 1/20 of it, the rest
// being the coupled RK4's orbit error of ~5 m); and against a reference (multi-rate, orbit
// tolerance 1e-13, attitude at half the step) the multi-rate run's error is that same RK4 error
// of the attitude (within 20 %). The inertial quaternion follows the orbit, where the coupled
// RK4 is the less accurate: there the multi-rate run is nearer the reference than the coupled
// run's step-halving difference. Same columns and sample times.
TEST(AttitudeScenario, MultiRateIsAsAccurateAsTheCoupledRk4) {
  AttitudeScenarioInput in;
  in.orbit = seed000_orbit();
  in.law = AttitudeScenarioInput::Law::kLaw17;
  in.initial_rates_deg_s = {0.01, 0.0744655, 0.01};
  in.step_s = 10;
  const JobTiming timing{2 * 86400.0, 600};
  const auto run = [&](bool adaptive, double step, double tolerance) {
    AttitudeScenarioInput copy = in;
    copy.orbit->adaptive = adaptive;
    if (adaptive) copy.orbit->rel_tolerance = tolerance;
    copy.step_s = step;
    Recorder rec;
    Control control;
    EXPECT_EQ(run_attitude_scenario(copy, timing, rec, control).status, RunStatus::kCompleted);
    return rec;
  };
  const Recorder multi_rate = run(true, 10, 1e-12), reference = run(true, 5, 1e-13);
  const Recorder coupled = run(false, 10, 0), coupled_half = run(false, 5, 0);
  ASSERT_EQ(multi_rate.rows.size(), coupled.rows.size());
  ASSERT_EQ(multi_rate.columns.size(), coupled.columns.size());
  for (std::size_t c = 0; c < coupled.columns.size(); ++c) {
    const std::string& name = coupled.columns[c].name;
    if (name == "altitude") continue;  // equal to the display's rounding in both
    double to_coupled = 0, multi_rate_error = 0, halving = 0;
    for (std::size_t i = 0; i < coupled.rows.size(); ++i) {
      to_coupled = std::max(to_coupled, std::abs(multi_rate.rows[i][c] - coupled.rows[i][c]));
      multi_rate_error = std::max(multi_rate_error, std::abs(multi_rate.rows[i][c] - reference.rows[i][c]));
      halving = std::max(halving, std::abs(coupled.rows[i][c] - coupled_half.rows[i][c]));
    }
    // The quaternion and the centre of mass (x..vz) follow the orbit, which the multi-rate run
    // integrates on its own adaptive steps: nearer the reference than RK4's step halving.
    const bool follows_the_orbit = (name.size() == 2 && name[0] == 'q') || name == "x" || name == "y" || name == "z" ||
                                   name == "vx" || name == "vy" || name == "vz";
    if (follows_the_orbit) {
      EXPECT_LE(multi_rate_error, halving) << name;
    } else {
      EXPECT_LE(to_coupled, 0.5 * halving) << name;
      EXPECT_LE(multi_rate_error, 1.2 * halving) << name;
    }
    EXPECT_GT(halving, 0.0) << name;
  }
}

}  // namespace
}  // namespace orbitlab::scenario
