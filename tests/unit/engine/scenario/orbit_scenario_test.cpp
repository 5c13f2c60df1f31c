#include "engine/scenario/orbit_scenario.h"

#include <cmath>
#include <cstring>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <Eigen/Geometry>

#include "engine/core/constants.h"
#include "engine/core/frames.h"
#include "engine/core/time.h"

namespace orbitlab::scenario {
namespace {

using ::testing::Contains;
using ::testing::Field;
using ::testing::HasSubstr;

struct Recorder : SampleSink {
  std::vector<ColumnInfo> columns;
  std::vector<double> times;
  std::vector<std::vector<double>> rows;
  void on_columns(const std::vector<ColumnInfo>& c) override { columns = c; }
  void on_sample(double t, std::span<const double> v) override {
    times.push_back(t);
    rows.emplace_back(v.begin(), v.end());
  }
  std::size_t column(const std::string& name) const {
    for (std::size_t k = 0; k < columns.size(); ++k)
      if (columns[k].name == name) return k;
    throw std::out_of_range(name);
  }
};

struct Control : RunControl {
  long polls_before_stop = -1;  // -1: never stop
  mutable long polls = 0;
  double last_progress = -1;
  bool stop_requested() const override {
    return polls_before_stop >= 0 && ++polls > polls_before_stop;
  }
  void on_progress(double f) override { last_progress = f; }
};

// The orbit of seed 000 (S0 section 1): 400 x 450 km, i 63 deg, RAAN 164 deg, omega 53.5 deg,
// starting at the ascending node.
OrbitScenarioInput seed000_orbit() {
  OrbitScenarioInput in;
  in.perigee_altitude_km = 400;
  in.apogee_altitude_km = 450;
  in.inclination_deg = 63;
  in.raan_deg = 164;
  in.arg_perigee_deg = 53.5;
  in.initial_arg_latitude_deg = 0;
  return in;
}

double summary(const RunOutcome& out, const std::string& name) {
  for (const auto& m : out.summary)
    if (m.name == name) return m.value;
  throw std::out_of_range(name);
}

// Point-mass gravity conserves energy and angular momentum; RK4 with 10 s steps on a 93-minute
// orbit (~560 steps per revolution) keeps both to better than 1e-9 over a day. The measured
// drift is ~1e-12; the bound leaves room for other compilers' rounding, not for a wrong method.
TEST(OrbitScenario, TwoBodyConservesEnergyAndAngularMomentum) {
  OrbitScenarioInput in = seed000_orbit();
  in.gravity = OrbitGravity::kPointMass;
  Recorder rec;
  Control control;
  const RunOutcome out = run_orbit_scenario(in, {86400, 600}, rec, control);
  ASSERT_EQ(out.status, RunStatus::kCompleted);
  EXPECT_LT(summary(out, "max_abs_relative_energy_drift"), 1e-9);

  const auto h_of = [&](const std::vector<double>& row) {
    const Eigen::Vector3d r(row[0], row[1], row[2]), v(row[3], row[4], row[5]);
    return r.cross(v);
  };
  const Eigen::Vector3d h0 = h_of(rec.rows.front());
  for (const auto& row : rec.rows) EXPECT_LT((h_of(row) - h0).norm() / h0.norm(), 1e-9);
  EXPECT_DOUBLE_EQ(control.last_progress, 1.0);
}

// J2 makes the node regress at dOmega/dt = -3/2 n J2 (R/p)^2 cos i (first-order secular rate).
// A least-squares slope of the osculating RAAN over one day averages the short-period terms;
// the 0.5 % tolerance covers the osculating-vs-mean difference of a and second-order terms.
TEST(OrbitScenario, J2NodalRegressionMatchesAnalyticRate) {
  const OrbitScenarioInput in = seed000_orbit();
  Recorder rec;
  Control control;
  const RunOutcome out = run_orbit_scenario(in, {86400, 60}, rec, control);
  ASSERT_EQ(out.status, RunStatus::kCompleted);
  const std::size_t raan = rec.column("raan");
  double unwrapped = rec.rows[0][raan], previous = unwrapped;
  double st = 0, sy = 0, stt = 0, sty = 0;
  for (std::size_t k = 0; k < rec.rows.size(); ++k) {
    unwrapped += std::remainder(rec.rows[k][raan] - previous, 360.0);
    previous = rec.rows[k][raan];
    const double t = rec.times[k];
    st += t, sy += unwrapped, stt += t * t, sty += t * unwrapped;
  }
  const double n_samples = static_cast<double>(rec.rows.size());
  const double slope_deg_s = (n_samples * sty - st * sy) / (n_samples * stt - st * st);

  const auto el = initial_elements(in);
  const double a = el.semi_major_axis_m, e = el.eccentricity;
  const double p = a * (1 - e * e);
  const double n = std::sqrt(constants::kEarthMu_m3_s2 / (a * a * a));
  const double ratio = constants::kEarthGravityRadius_m / p;
  const double analytic_deg_s =
      -1.5 * n * constants::kEarthJ2 * ratio * ratio * std::cos(el.inclination_rad) *
      constants::kRadToDeg;
  EXPECT_NEAR(slope_deg_s / analytic_deg_s, 1.0, 5e-3);
  // About -3.6 deg/day for this orbit.
  EXPECT_NEAR(analytic_deg_s * 86400, -3.6, 0.05);
  EXPECT_LT(summary(out, "max_abs_relative_energy_drift"), 1e-9);
}

// With the Earth-fixed 16x16 field the Jacobi integral (energy in the frame rotating with the
// Earth) is conserved; a field turned the wrong way or at the wrong rate breaks it at ~1e-6.
// Measured drift ~1e-11 over a day with 10 s steps; bound 1e-9 as for the two-body case.
TEST(OrbitScenario, HarmonicFieldConservesTheJacobiIntegral) {
  OrbitScenarioInput in = seed000_orbit();
  in.gravity = OrbitGravity::kSphericalHarmonics;
  in.epoch_utc = "2007-09-21T09:10:34Z";
  Recorder rec;
  Control control;
  const RunOutcome out = run_orbit_scenario(in, {86400, 600}, rec, control);
  ASSERT_EQ(out.status, RunStatus::kCompleted);
  EXPECT_LT(summary(out, "max_abs_relative_energy_drift"), 1e-9);
  // The tesseral terms make the orbit differ from the J2-only one by kilometres in a day.
  OrbitScenarioInput j2 = in;
  j2.gravity = OrbitGravity::kJ2;
  Recorder rec_j2;
  run_orbit_scenario(j2, {86400, 600}, rec_j2, control);
  const auto& a = rec.rows.back();
  const auto& b = rec_j2.rows.back();
  const double separation_km = std::hypot(a[0] - b[0], a[1] - b[1], a[2] - b[2]);
  EXPECT_GT(separation_km, 0.1);
  EXPECT_LT(separation_km, 50.0);
}

// At the ascending node the ground track is on the equator, at east longitude RAAN - GMST.
// S0's epoch 2007-09-21 09:10:34 UTC: GMST = 134.21 deg (IAU 1982), so lambda = 29.79 deg.
TEST(OrbitScenario, GroundTrackStartsAtTheNodeLongitude) {
  OrbitScenarioInput in = seed000_orbit();
  in.epoch_utc = "2007-09-21T09:10:34Z";
  Recorder rec;
  Control control;
  run_orbit_scenario(in, {600, 60}, rec, control);
  EXPECT_NEAR(rec.rows[0][rec.column("latitude")], 0.0, 1e-9);
  const double gmst_deg = time::greenwich_mean_sidereal_angle_rad(
                              time::julian_date(time::parse_iso8601(in.epoch_utc))) *
                          constants::kRadToDeg;
  EXPECT_NEAR(rec.rows[0][rec.column("longitude")], std::remainder(164.0 - gmst_deg, 360.0), 1e-9);
  EXPECT_GT(rec.rows[1][rec.column("latitude")], 0.0);  // going north
}

// Drag on a circular equatorial orbit in the static exponential atmosphere (point-mass field, so
// the geodetic height stays 400 km): da/dt = -rho B a^2 v_rel^2 v / mu with v_rel = v - w_E r
// (the atmosphere co-rotates). Over a day a falls ~40 m, changing rho by < 0.1 %; 1 % tolerance.
TEST(OrbitScenario, DragDecayMatchesTheAnalyticRateOnAnEquatorialOrbit) {
  OrbitScenarioInput in;
  in.semi_major_axis_km = 6778.137;
  in.eccentricity = 0;
  in.gravity = OrbitGravity::kPointMass;
  DragInput drag;
  drag.atmosphere = environment::AtmosphereKind::kExponential;
  drag.cd_area_over_mass_m2_kg = 0.01;
  in.drag = drag;
  Recorder rec;
  Control control;
  const RunOutcome out = run_orbit_scenario(in, {86400, 60}, rec, control);
  const double mu = constants::kEarthMu_m3_s2, a = 6778137.0;
  const double v = std::sqrt(mu / a), v_rel = v - frames::kEarthRotationRate_rad_s * a;
  const double rate_km_day = -3.725e-12 * 0.01 * a * a * v_rel * v_rel * v / mu * 86400 / 1e3;
  EXPECT_NEAR(summary(out, "mean_semi_major_axis_rate") / rate_km_day, 1.0, 0.01);
  EXPECT_LT(summary(out, "relative_energy_drift"), 0.0);  // energy only leaves
}

// S0's configuration: 16x16 field and GOST drag (F10.7 = F81 = 150, Ap = 12). The orbit decays
// by tens of metres a day, as expected at 400-450 km for C_D A/m = 1.8e-3 m^2/kg.
TEST(OrbitScenario, Seed000FullModelDecays) {
  OrbitScenarioInput in = seed000_orbit();
  in.gravity = OrbitGravity::kSphericalHarmonics;
  in.epoch_utc = "2007-09-21T09:10:34Z";
  DragInput drag;
  drag.cd_area_over_mass_m2_kg = 1.8e-3;
  in.drag = drag;
  Recorder rec;
  Control control;
  const RunOutcome out = run_orbit_scenario(in, {2 * 86400, 60}, rec, control);
  const double rate = summary(out, "mean_semi_major_axis_rate");
  EXPECT_LT(rate, -0.01);
  EXPECT_GT(rate, -0.2);
  // The one-revolution moving mean of a shows the decay sample by sample: it falls by about
  // the secular rate over the second day (measured 34 m against 24 m/day), while the osculating
  // a swings by +-8 km. The tesseral terms move the mean itself by ~10 m within a day, hence 50 %.
  const std::size_t mean_a = rec.column("mean_semi_major_axis");
  const double fall_km = rec.rows[1440][mean_a] - rec.rows.back()[mean_a];
  EXPECT_NEAR(fall_km, -rate, 0.5 * std::abs(rate));
}

// The same orbit in NRLMSISE-00 (J2 field, one day): the two models agree on the density at
// 400-450 km to tens of per cent at S0's moderate activity (docs/atmosphere-nrlmsise00.md), so
// the decay rates must too; a factor 1.5 either way would mean a wrong unit or input mapping.
TEST(OrbitScenario, Seed000OrbitDecaysInNrlmsise00AsInGost) {
  OrbitScenarioInput in = seed000_orbit();
  in.epoch_utc = "2007-09-21T09:10:34Z";
  DragInput drag;
  drag.cd_area_over_mass_m2_kg = 1.8e-3;
  in.drag = drag;
  Recorder gost_rec, msis_rec;
  Control control;
  const double gost = summary(run_orbit_scenario(in, {86400, 60}, gost_rec, control), "mean_semi_major_axis_rate");
  in.drag->atmosphere = environment::AtmosphereKind::kNrlmsise00;
  const double msis = summary(run_orbit_scenario(in, {86400, 60}, msis_rec, control), "mean_semi_major_axis_rate");
  EXPECT_LT(msis, 0.0);
  EXPECT_GT(msis / gost, 1 / 1.5);
  EXPECT_LT(msis / gost, 1.5);

  // A geomagnetic storm in the 3-hour history heats the thermosphere: faster decay.
  in.drag->ap = 4;
  Recorder quiet_rec, storm_rec;
  const double quiet = summary(run_orbit_scenario(in, {86400, 60}, quiet_rec, control), "mean_semi_major_axis_rate");
  in.drag->ap_history = {150, 200, 180, 150, 120, 100, 60};
  const double storm = summary(run_orbit_scenario(in, {86400, 60}, storm_rec, control), "mean_semi_major_axis_rate");
  EXPECT_LT(storm, 1.5 * quiet);
}

TEST(OrbitScenario, MoonAndSunPerturbTheOrbitSlightly) {
  OrbitScenarioInput in = seed000_orbit();
  in.epoch_utc = "2023-01-30T00:00:00Z";
  Recorder plain, perturbed;
  Control control;
  run_orbit_scenario(in, {86400, 3600}, plain, control);
  in.sun_gravity = in.moon_gravity = true;
  run_orbit_scenario(in, {86400, 3600}, perturbed, control);
  const auto& a = plain.rows.back();
  const auto& b = perturbed.rows.back();
  const double shift_m = 1e3 * std::hypot(a[0] - b[0], a[1] - b[1], a[2] - b[2]);
  EXPECT_GT(shift_m, 1.0);      // ~1e-6 m/s^2 over a day
  EXPECT_LT(shift_m, 2000.0);
}

// RKF78 samples by dense output on the same grid as RK4, and both agree to the RK4 error (5 s
// steps: ~1 mm after two hours, 5 mm allowed).
TEST(OrbitScenario, AdaptiveIntegratorSamplesTheSameGrid) {
  OrbitScenarioInput in = seed000_orbit();
  Recorder fixed, adaptive;
  Control control;
  in.step_s = 5;
  run_orbit_scenario(in, {7200, 100}, fixed, control);
  in.adaptive = true;
  in.step_s = 60;
  const RunOutcome out = run_orbit_scenario(in, {7200, 100}, adaptive, control);
  ASSERT_EQ(adaptive.times, fixed.times);
  for (std::size_t k = 0; k < fixed.rows.size(); ++k) {
    const auto& a = fixed.rows[k];
    const auto& b = adaptive.rows[k];
    EXPECT_LT(1e3 * std::hypot(a[0] - b[0], a[1] - b[1], a[2] - b[2]), 5e-3) << fixed.times[k];
  }
  EXPECT_LT(summary(out, "max_abs_relative_energy_drift"), 1e-12);
}

// #14 item 11: RKF78 steps to duration_s whatever the sampling, so the final sample (and the
// final_* summary) is the same state at every sample interval. When the last step landed on the
// end while an earlier sample was taken from its dense output, the final row used to repeat
// that earlier sample (458 km off at 1e-13 with 10 s samples).
TEST(OrbitScenario, AdaptiveFinalSampleIsTheStateAtTheEndAtAnyInterval) {
  for (double tolerance : {1e-10, 1e-13}) {
    OrbitScenarioInput in = seed000_orbit();
    in.gravity = OrbitGravity::kJ2;
    in.adaptive = true;
    in.rel_tolerance = tolerance;
    Control control;
    Recorder end_only;
    const RunOutcome reference = run_orbit_scenario(in, {86400, 86400}, end_only, control);
    for (double interval : {10.0, 30.0, 60.0}) {
      Recorder rec;
      const RunOutcome out = run_orbit_scenario(in, {86400, interval}, rec, control);
      ASSERT_EQ(rec.times.back(), 86400);
      for (std::size_t c = 0; c < rec.columns.size(); ++c) {
        if (rec.columns[c].name.find("mean") != std::string::npos) continue;  // a moving mean over the samples
        EXPECT_EQ(rec.rows.back()[c], end_only.rows.back()[c]) << rec.columns[c].name << ", " << tolerance << " at " << interval << " s";
      }
      EXPECT_NE(rec.rows.back()[0], rec.rows[rec.rows.size() - 2][0]);
      for (const auto& m : reference.summary) {
        if (m.name.rfind("final_", 0) == 0) {
          EXPECT_EQ(summary(out, m.name), m.value) << m.name << " at " << interval << " s";
        }
      }
    }
  }
}

TEST(OrbitScenario, SamplesLandOnTheGridAndTheEnd) {
  Recorder rec;
  Control control;
  run_orbit_scenario(seed000_orbit(), {1000, 300}, rec, control);
  EXPECT_EQ(rec.times, (std::vector<double>{0, 300, 600, 900, 1000}));
  EXPECT_EQ(rec.columns.size(), rec.rows.front().size());
  EXPECT_NEAR(rec.rows.front()[rec.column("altitude")], 400.0 + 50.0 * 0, 30.0);
}

TEST(OrbitScenario, SameInputGivesBitIdenticalSamples) {
  Recorder first, second;
  Control c1, c2;
  run_orbit_scenario(seed000_orbit(), {7200, 60}, first, c1);
  run_orbit_scenario(seed000_orbit(), {7200, 60}, second, c2);
  // Bit for bit (NaN included, which == would not call equal).
  ASSERT_EQ(first.rows.size(), second.rows.size());
  for (std::size_t k = 0; k < first.rows.size(); ++k) {
    ASSERT_EQ(first.rows[k].size(), second.rows[k].size());
    EXPECT_EQ(std::memcmp(first.rows[k].data(), second.rows[k].data(), first.rows[k].size() * sizeof(double)), 0);
  }
}

TEST(OrbitScenario, StopRequestEndsTheRunAsCancelled) {
  Recorder rec;
  Control control;
  control.polls_before_stop = 100;
  const RunOutcome out = run_orbit_scenario(seed000_orbit(), {86400, 60}, rec, control);
  EXPECT_EQ(out.status, RunStatus::kCancelled);
  EXPECT_LT(rec.rows.size(), 20u);
}

std::vector<FieldError> errors_for(const OrbitScenarioInput& in, JobTiming timing = {3600, 60}) {
  return validate_orbit_scenario(in, timing, JobLimits{});
}

TEST(OrbitValidation, AcceptsTheSeedOrbit) { EXPECT_TRUE(errors_for(seed000_orbit()).empty()); }

TEST(OrbitValidation, RejectsBadFieldsWithTheirPaths) {
  const auto path_is = [](const std::string& p) { return Field(&FieldError::path, p); };
  EXPECT_THAT(errors_for(seed000_orbit(), {-5, 60}), Contains(path_is("duration_s")));
  EXPECT_THAT(errors_for(seed000_orbit(), {3600, 0}), Contains(path_is("sample_interval_s")));
  // Absurd sample count: a year at 1 ms.
  EXPECT_THAT(errors_for(seed000_orbit(), {3600, 1e-4}), Contains(path_is("sample_interval_s")));

  OrbitScenarioInput below = seed000_orbit();
  below.perigee_altitude_km = -10;
  EXPECT_THAT(errors_for(below), Contains(path_is("orbit.perigee_altitude_km")));

  OrbitScenarioInput hyperbolic;
  hyperbolic.semi_major_axis_km = 7000;
  hyperbolic.eccentricity = 1.2;
  const auto e_errors = errors_for(hyperbolic);
  ASSERT_THAT(e_errors, Contains(path_is("orbit.eccentricity")));
  EXPECT_THAT(e_errors.front().message, HasSubstr("[0, 1)"));

  OrbitScenarioInput grazing;
  grazing.semi_major_axis_km = 7000;
  grazing.eccentricity = 0.2;  // perigee 5600 km from the centre
  EXPECT_THAT(errors_for(grazing), Contains(path_is("orbit.semi_major_axis_km")));

  OrbitScenarioInput half = seed000_orbit();
  half.apogee_altitude_km.reset();
  EXPECT_THAT(errors_for(half), Contains(path_is("orbit.apogee_altitude_km")));

  OrbitScenarioInput inverted = seed000_orbit();
  inverted.apogee_altitude_km = 300;
  EXPECT_THAT(errors_for(inverted), Contains(path_is("orbit.apogee_altitude_km")));

  // #14 item 6: refused at submission, not failed at run time.
  OrbitScenarioInput far = seed000_orbit();
  far.apogee_altitude_km = 1e308;
  EXPECT_THAT(errors_for(far), Contains(path_is("orbit.apogee_altitude_km")));
  OrbitScenarioInput huge;
  huge.semi_major_axis_km = 1e300;
  huge.eccentricity = 0;
  EXPECT_THAT(errors_for(huge), Contains(path_is("orbit.semi_major_axis_km")));

  OrbitScenarioInput steep = seed000_orbit();
  steep.inclination_deg = 190;
  EXPECT_THAT(errors_for(steep), Contains(path_is("orbit.inclination_deg")));

  OrbitScenarioInput deep = seed000_orbit();
  deep.gravity = OrbitGravity::kSphericalHarmonics;
  deep.gravity_degree = 71;
  EXPECT_THAT(errors_for(deep), Contains(path_is("orbit.gravity_degree")));
  deep.gravity_degree = 8;
  deep.gravity_order = 9;
  EXPECT_THAT(errors_for(deep), Contains(path_is("orbit.gravity_order")));
  OrbitScenarioInput misplaced = seed000_orbit();
  misplaced.gravity_degree = 8;  // with J2
  EXPECT_THAT(errors_for(misplaced), Contains(path_is("orbit.gravity_degree")));
  OrbitScenarioInput bad_epoch = seed000_orbit();
  bad_epoch.epoch_utc = "21.09.2007";
  EXPECT_THAT(errors_for(bad_epoch), Contains(path_is("orbit.epoch_utc")));

  OrbitScenarioInput draggy = seed000_orbit();
  draggy.drag = DragInput{};
  EXPECT_THAT(errors_for(draggy), Contains(path_is("orbit.drag.cd_area_over_mass_m2_kg")));
  draggy.drag->cd_area_over_mass_m2_kg = 0.01;
  draggy.drag->ap = 500;
  EXPECT_THAT(errors_for(draggy), Contains(path_is("orbit.drag.ap")));
  draggy.drag->ap = 12;
  draggy.drag->ap_history = {12, 12, 12, 12, 12, 12, 12};  // GOST reads no history
  EXPECT_THAT(errors_for(draggy), Contains(path_is("orbit.drag.ap_history")));
  draggy.drag->atmosphere = environment::AtmosphereKind::kNrlmsise00;
  EXPECT_TRUE(errors_for(draggy).empty());
  draggy.drag->ap_history[3] = 500;
  EXPECT_THAT(errors_for(draggy), Contains(path_is("orbit.drag.ap_history[3]")));
  draggy.drag->ap_history = {12, 12, 12, 12, 12, 12};
  EXPECT_THAT(errors_for(draggy), Contains(path_is("orbit.drag.ap_history")));
  draggy.drag->ap_history.clear();
  draggy.perigee_altitude_km = 100;
  EXPECT_TRUE(errors_for(draggy).empty());  // NRLMSISE-00 has no lower limit above the ground
  draggy.drag->atmosphere = environment::AtmosphereKind::kGost2004;
  EXPECT_THAT(errors_for(draggy), Contains(path_is("orbit.drag")));

  OrbitScenarioInput loose = seed000_orbit();
  loose.rel_tolerance = 1e-9;  // without RKF78
  EXPECT_THAT(errors_for(loose), Contains(path_is("orbit.rel_tolerance")));
  loose.adaptive = true;
  loose.rel_tolerance = 1e-3;
  EXPECT_THAT(errors_for(loose), Contains(path_is("orbit.rel_tolerance")));

  OrbitScenarioInput coarse = seed000_orbit();
  coarse.step_s = 1000;  // fewer than 20 steps per 93-minute revolution
  EXPECT_THAT(errors_for(coarse), Contains(path_is("orbit.step_s")));
}

TEST(OrbitValidation, RunRefusesInvalidInput) {
  Recorder rec;
  Control control;
  EXPECT_THROW(run_orbit_scenario(seed000_orbit(), {-1, 60}, rec, control),
               std::invalid_argument);
}

}  // namespace
}  // namespace orbitlab::scenario
