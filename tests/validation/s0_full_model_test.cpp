// Validation of seed 000's full model (section 2): the orbit under 16x16 gravity and GOST drag in
// the Greenwich frame, coupled with the attitude under gravity-gradient, aerodynamic and control
// torques. Runs cover the paper's cases over one to 140 days; bounds are stated per case.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <vector>
#include <functional>

#include <gtest/gtest.h>

#include <Eigen/Geometry>

#include "engine/attitude/averaging.h"
#include "engine/attitude/full_model.h"
#include "engine/attitude/linear_analysis.h"
#include "engine/attitude/passive_search.h"
#include "engine/core/constants.h"
#include "engine/integrate/rk4.h"
#include "engine/core/kepler.h"
#include "tests/support/seed000_orbit.h"

namespace orbitlab::attitude {
namespace {

using Eigen::Vector3d;
using constants::kDegToRad;
using constants::kRadToDeg;

orbit::ForceModelSettings seed000_forces() {
  orbit::ForceModelSettings s;
  s.gravity = orbit::ForceModelSettings::Gravity::kSphericalHarmonics;
  s.degree = s.order = 16;
  s.epoch_utc = time::moscow_decree_to_utc({2007, 9, 21, 12, 10, 34});
  orbit::DragSettings drag;
  drag.atmosphere.kind = environment::AtmosphereKind::kGost2004;
  drag.atmosphere.weather.kp = environment::kp_from_ap(12);  // S0: F10.7 = F81 = 150, Ap = 12
  drag.cd_area_over_mass_m2_kg = 1.81e-3;
  s.drag = drag;
  return s;
}

struct Extremes {
  double max_abs_h = 0;        // max over the run of |H|
  double steady_max_abs_h = 0; // the same after the transient
  Vector3d final_h;
  Angles final_angles{};
  double max_gamma_deg = 0, max_beta_deg = 0, max_delta_dev_deg = 0;  // after the transient
};

// RK4 with 2 s steps (the fastest closed-loop root, -0.077 1/s for law 19, times 2 s is far
// inside RK4's stability region), B re-orthonormalised after every step.
Extremes run(ControlLaw law, const FullModelSettings& settings, const Angles& angles, const Vector3d& omega,
             double duration_s, double transient_s, const Angles& reference) {
  static const orbit::ForceModel forces(seed000_forces());
  const FullModel model(forces, settings, law);
  Vector18 x = model.initial_state(testing::seed000_orbit(forces.mu()), angles, omega, Vector3d::Zero());
  const auto f = [&](double t, const Vector18& y) { return model.derivative(t, y); };
  Extremes e;
  for (double t = 0; t < duration_s;) {
    x = integrate::rk4_step(f, t, x, 2.0);
    t += 2.0;
    FullModel::orthonormalise(x);
    const Vector3d h = x.segment<3>(15);
    e.max_abs_h = std::max(e.max_abs_h, h.norm());
    if (t >= transient_s) e.steady_max_abs_h = std::max(e.steady_max_abs_h, h.norm());
    if (t >= transient_s && std::fmod(t, 60.0) == 0) {
      const FullModelOutputs o = model.outputs(t, x);
      e.max_gamma_deg = std::max(e.max_gamma_deg, std::abs(std::remainder(o.angles.gamma - reference.gamma, 2 * constants::kPi)) * kRadToDeg);
      e.max_beta_deg = std::max(e.max_beta_deg, std::abs(o.angles.beta - reference.beta) * kRadToDeg);
      e.max_delta_dev_deg = std::max(e.max_delta_dev_deg, std::abs(o.angles.delta - reference.delta) * kRadToDeg);
    }
  }
  e.final_h = x.segment<3>(15);
  return e;
}

double seed000_omega0() {
  return std::sqrt(constants::kEarthMu_m3_s2 / std::pow(constants::kEarthEquatorialRadius_m + 425e3, 3));
}

// Section 5 / fig 9-11: law (17) from (14) (rate errors 0.01 deg/s) with gamma = delta = beta = 0
// and H = 0. Over two days the angles settle near (7) (delta offset by the aerodynamic torque,
// as in S0's fig 9) and H stays bounded. Measured: gamma, beta within 0.06 deg, delta offset
// 1.08 deg, |H| <= 1.84 N m s; the bounds leave a factor of about 3 to 8.
TEST(S0FullModel, Law17HoldsOrbitalOrientationWithBoundedMomentum) {
  FullModelSettings s;
  s.orbit_rate_rad_s = seed000_omega0();
  const auto pitch = law17_triple_root_gains(seed000_gyrostat());
  s.gains.k_h = Vector3d(3.00e-4, pitch.k_h2, 3.00e-4);
  s.gains.k_omega = Vector3d(78.00, pitch.k_omega2, 26.16);
  const double e = 0.01 * kDegToRad;
  const Extremes r = run(ControlLaw::kLaw17, s, {0, 0, 0}, Vector3d(e, s.orbit_rate_rad_s + e, e), 2 * 86400, 6 * 3600, {0, 0, 0});
  RecordProperty("max_abs_h", std::to_string(r.max_abs_h));
  RecordProperty("max_gamma_deg", std::to_string(r.max_gamma_deg));
  RecordProperty("max_beta_deg", std::to_string(r.max_beta_deg));
  RecordProperty("max_delta_dev_deg", std::to_string(r.max_delta_dev_deg));
  EXPECT_LT(r.max_gamma_deg, 0.5);
  EXPECT_LT(r.max_beta_deg, 0.5);
  EXPECT_LT(r.max_delta_dev_deg, 3.0);
  EXPECT_LT(r.max_abs_h, 10.0);
}

// Section 5 / figs 9-11 over the paper's whole 140 days, with the preset's 10 s RK4 step
// (halving it moves the angles by < 5e-4 deg and H by < 2e-4 N m s, see the issue-4 benchmark).
// "The gyrostatic moment stays bounded": after the first 10 days (which hold the transient's
// 1.84 N m s) no 10-day window exceeds 0.7 N m s (measured 0.35..0.52) and the last window holds
// no more than 1.25 times the second (measured 0.94): nothing accumulates. "The angles settle":
// after the 4 h transient of the figures' left halves, gamma and beta stay within 0.15 deg
// (measured 0.081/0.079) and delta keeps the aerodynamic offset of fig 9 within -0.3..2.5 deg
// (measured 0.009..1.44), its mean over the last 10 days within 0.3..1.5 deg (measured 0.79).
TEST(S0FullModel, Law17Over140DaysKeepsMomentumBoundedAndAnglesSettled) {
  static const orbit::ForceModel forces(seed000_forces());
  FullModelSettings s;
  s.orbit_rate_rad_s = seed000_omega0();
  const auto pitch = law17_triple_root_gains(seed000_gyrostat());
  s.gains.k_h = Vector3d(3.00e-4, pitch.k_h2, 3.00e-4);
  s.gains.k_omega = Vector3d(78.00, pitch.k_omega2, 26.16);
  const FullModel model(forces, s, ControlLaw::kLaw17);
  const double e = 0.01 * kDegToRad;
  Vector18 x = model.initial_state(testing::seed000_orbit(forces.mu()), Angles{0, 0, 0},
                                   Vector3d(e, s.orbit_rate_rad_s + e, e), Vector3d::Zero());
  const auto f = [&](double t, const Vector18& y) { return model.derivative(t, y); };
  constexpr double kStep = 10, kDay = 86400, kWindow = 10 * kDay, kTransient = 4 * 3600;
  std::vector<double> window_max_h(14, 0.0);
  double max_gamma = 0, max_beta = 0, min_delta = INFINITY, max_delta = -INFINITY;
  double last_window_delta_sum = 0;
  int last_window_count = 0;
  for (double t = 0; t < 140 * kDay;) {
    x = integrate::rk4_step(f, t, x, kStep);
    t += kStep;
    FullModel::orthonormalise(x);
    ASSERT_TRUE(x.allFinite()) << "t = " << t;
    const auto window = std::min<std::size_t>(13, static_cast<std::size_t>(t / kWindow));
    window_max_h[window] = std::max(window_max_h[window], x.segment<3>(15).norm());
    if (t >= kTransient && std::fmod(t, 60.0) == 0) {
      const Angles a = FullModel::angles_from(FullModel::attitude_matrix(x));
      max_gamma = std::max(max_gamma, std::abs(a.gamma) * kRadToDeg);
      max_beta = std::max(max_beta, std::abs(a.beta) * kRadToDeg);
      min_delta = std::min(min_delta, a.delta * kRadToDeg);
      max_delta = std::max(max_delta, a.delta * kRadToDeg);
      if (window == 13) {
        last_window_delta_sum += a.delta * kRadToDeg;
        ++last_window_count;
      }
    }
  }
  const double later_max_h = *std::max_element(window_max_h.begin() + 1, window_max_h.end());
  const double last_mean_delta = last_window_delta_sum / last_window_count;
  RecordProperty("first_window_max_h", std::to_string(window_max_h[0]));
  RecordProperty("later_windows_max_h", std::to_string(later_max_h));
  RecordProperty("max_gamma_deg", std::to_string(max_gamma));
  RecordProperty("max_beta_deg", std::to_string(max_beta));
  RecordProperty("delta_range_deg", std::to_string(min_delta) + ".." + std::to_string(max_delta));
  RecordProperty("last_window_mean_delta_deg", std::to_string(last_mean_delta));
  for (std::size_t k = 0; k < window_max_h.size(); ++k) {
    std::printf("days %3zu-%3zu: max |H| = %.4f N m s\n", 10 * k, 10 * k + 10, window_max_h[k]);
  }
  std::printf("gamma <= %.4f, beta <= %.4f, delta %.4f..%.4f deg, last-10-day mean delta %.4f deg\n",
              max_gamma, max_beta, min_delta, max_delta, last_mean_delta);
  EXPECT_LT(later_max_h, 0.7);
  EXPECT_LT(window_max_h[13], 1.25 * window_max_h[1]);
  EXPECT_LT(max_gamma, 0.15);
  EXPECT_LT(max_beta, 0.15);
  EXPECT_GT(min_delta, -0.3);
  EXPECT_LT(max_delta, 2.5);
  EXPECT_GT(last_mean_delta, 0.3);
  EXPECT_LT(last_mean_delta, 1.5);
}

// Section 6 / figs 12-14: over the paper's 8 days law (19) holds the unstable equilibrium (20)
// with H near zero, from omega1 = omega2 = omega3 + omega0 = 0.01 deg/s. Measured after the 7 h
// transient of the figures' left halves: gamma within 0.64 deg, beta 0.10, delta 0.05 deg of
// (20); |H| at most 0.134 N m s (6.63 during the transient) and 0.030 at the end. Bounds: a
// factor of 3 to 10 ("H close to zero and practically not growing over the whole interval").
TEST(S0FullModel, Law19HoldsTheUnstableEquilibriumWithMomentumNearZero) {
  FullModelSettings s;
  s.orbit_rate_rad_s = seed000_omega0();
  const auto yaw = law19_triple_root_gains(seed000_gyrostat(), 5.30e-3);
  s.gains.k_h = Vector3d(-0.1, 0.05, yaw.k_h3);
  s.gains.k_omega = Vector3d(300, 300, yaw.k_omega3);
  s.gains.k_a = Vector3d(0.055, 0.1, yaw.k_a3);
  const double e = 0.01 * kDegToRad;
  const Angles eq20{constants::kPi / 2, -constants::kPi / 2, 0};
  const Extremes r = run(ControlLaw::kLaw19, s, eq20, Vector3d(e, e, -s.orbit_rate_rad_s + e), 8 * 86400, 7 * 3600, eq20);
  std::printf("law 19, 8 days: max |H| %.4f (after 7 h %.4f), final |H| %.4f N m s; gamma %.4f, beta %.4f, delta %.4f deg\n",
              r.max_abs_h, r.steady_max_abs_h, r.final_h.norm(), r.max_gamma_deg, r.max_beta_deg, r.max_delta_dev_deg);
  RecordProperty("max_abs_h", std::to_string(r.max_abs_h));
  RecordProperty("steady_max_abs_h", std::to_string(r.steady_max_abs_h));
  RecordProperty("final_h", std::to_string(r.final_h.norm()));
  RecordProperty("max_gamma_deg", std::to_string(r.max_gamma_deg));
  RecordProperty("max_beta_deg", std::to_string(r.max_beta_deg));
  RecordProperty("max_delta_dev_deg", std::to_string(r.max_delta_dev_deg));
  EXPECT_LT(r.max_gamma_deg, 2.0);
  EXPECT_LT(r.max_beta_deg, 0.5);
  EXPECT_LT(r.max_delta_dev_deg, 0.5);
  EXPECT_LT(r.steady_max_abs_h, 0.5);
  EXPECT_LT(r.final_h.norm(), 0.3);
}

// Section 4: over 8 days law (15) (toward gamma = delta = beta = 0) accumulates about 23 times the
// wheel momentum of law (11) toward the averaged A0 (gamma = -0.002, delta = 0.801,
// beta = -0.005 deg), both with xi = 0.01 1/s from (14). Measured: |H| = 302.5 N m s with (15),
// 13.0 with (11): ratio 23.26. The tolerance (+-2) allows for the unprinted ballistic coefficient
// and omega_0, which set the aerodynamic torque both laws fight.
TEST(S0FullModel, Law11WithAveragedA0AccumulatesFarLessMomentumThanLaw15) {
  FullModelSettings s;
  s.orbit_rate_rad_s = seed000_omega0();
  s.gains.xi = 0.01;
  const double e = 0.01 * kDegToRad;
  const Vector3d omega14(e, s.orbit_rate_rad_s + e, e);
  const Extremes law15 = run(ControlLaw::kLaw15, s, {0, 0, 0}, omega14, 8 * 86400, 0, {0, 0, 0});
  const Angles a0{-0.002 * kDegToRad, 0.801 * kDegToRad, -0.005 * kDegToRad};
  s.reference_a0 = a0;
  const Extremes law11 = run(ControlLaw::kLaw11, s, a0, omega14, 8 * 86400, 0, a0);
  const double ratio = law15.final_h.norm() / law11.final_h.norm();
  RecordProperty("h15", std::to_string(law15.final_h.norm()));
  RecordProperty("h11", std::to_string(law11.final_h.norm()));
  RecordProperty("ratio", std::to_string(ratio));
  EXPECT_NEAR(ratio, 23.0, 2.0);
}

// A0 of (13): the passive motion from these initial conditions over 2 days on RK4 at 2 s, A(t)
// every 60 s, averaged by Gauss-Newton from gamma = delta = beta = 0 (as the preset runs it).
AveragingResult average_passive_motion(const orbit::ForceModel& forces, const FullModelSettings& s, const frames::State& orbit,
                                       const Angles& angles, const Vector3d& omega) {
  const FullModel model(forces, s, ControlLaw::kPassive);
  Vector18 x = model.initial_state(orbit, angles, omega, Vector3d::Zero());
  const auto f = [&](double t, const Vector18& y) { return model.derivative(t, y); };
  std::vector<Eigen::Matrix3d> samples;
  for (double t = 0; t <= 2 * 86400;) {
    if (std::fmod(t, 60.0) == 0) samples.push_back(FullModel::attitude_matrix(x));
    x = integrate::rk4_step(f, t, x, 2.0);
    t += 2.0;
    FullModel::orthonormalise(x);
  }
  return average_attitude(samples, {0, 0, 0});
}

// Section 4: A0 = the orthogonal matrix closest in the mean (13) to A(t) of the passive mode of
// section 3 over T = 2 days. From the paper's passive initial conditions (gamma = 0.06,
// delta = 1.34, beta = -0.07 deg, omega = (-1.35e-5, 0.0655, 8.68e-6) deg/s) the Gauss-Newton
// averaging must land near the printed A0: gamma = -0.002, delta = 0.801, beta = -0.005 deg.
// Measured: -0.0022, 0.8023, -0.0066 deg in 4 iterations. Tolerances (0.002 / 0.01 / 0.003 deg)
// cover the unprinted ballistic coefficient, which sets the aerodynamic share of A(t).
TEST(S0FullModel, AveragingThePassiveModeGivesThePrintedA0) {
  static const orbit::ForceModel forces(seed000_forces());
  FullModelSettings s;
  s.orbit_rate_rad_s = seed000_omega0();
  const double d = kDegToRad;
  const AveragingResult r = average_passive_motion(forces, s, testing::seed000_orbit(forces.mu()), Angles{0.06 * d, 1.34 * d, -0.07 * d},
                                                   Vector3d(-1.35e-5 * d, 0.0655 * d, 8.68e-6 * d));
  RecordProperty("gamma_deg", std::to_string(r.angles.gamma * kRadToDeg));
  RecordProperty("delta_deg", std::to_string(r.angles.delta * kRadToDeg));
  RecordProperty("beta_deg", std::to_string(r.angles.beta * kRadToDeg));
  RecordProperty("iterations", std::to_string(r.iterations));
  EXPECT_TRUE(r.converged);
  EXPECT_LT(r.psi_history.back(), r.psi_history.front());
  // Gauss-Newton and the closed-form polar factor agree.
  EXPECT_NEAR(r.angles.delta, r.polar_angles.delta, 1e-9);
  EXPECT_NEAR(r.angles.gamma, r.polar_angles.gamma, 1e-9);
  EXPECT_NEAR(r.angles.delta * kRadToDeg, 0.801, 0.01);
  EXPECT_NEAR(r.angles.gamma * kRadToDeg, -0.002, 0.002);
  EXPECT_NEAR(r.angles.beta * kRadToDeg, -0.005, 0.003);
}

// Section 4's best variant of issue 20's study (docs/data/seed000-sections-3-4/a0-averaging.csv):
// A0 averaged over 2 days of the passive motion from orbitlab's own section-3 search (partials
// of the motion without aerodynamics) rather than from the printed initial conditions. Measured:
// gamma -0.00207, delta 0.8022, beta -0.00663 deg. Tolerance 10 % of the printed gamma and
// delta; beta is not reached on the study's grid (every variant but the exact partials, whose
// gamma is 12 times off, gives -0.0066 against the printed -0.005): checked within -0.0070 ..
// -0.0060 deg so that a change shows.
TEST(S0FullModel, AveragingFromOrbitlabsOwnSearchIsTheClosestA0) {
  static const orbit::ForceModel forces(seed000_forces());
  FullModelSettings s;
  s.orbit_rate_rad_s = seed000_omega0();
  const frames::State orbit = testing::seed000_orbit(forces.mu());
  const PassiveSearchResult found = search_passive_mode(forces, s, orbit, {});
  const AveragingResult r = average_passive_motion(forces, s, orbit, found.angles, found.omega);
  RecordProperty("a0_deg", std::to_string(r.angles.gamma * kRadToDeg) + " " + std::to_string(r.angles.delta * kRadToDeg) +
                               " " + std::to_string(r.angles.beta * kRadToDeg));
  EXPECT_TRUE(r.converged);
  EXPECT_NEAR(r.angles.gamma * kRadToDeg, -0.002, 0.1 * 0.002);
  EXPECT_NEAR(r.angles.delta * kRadToDeg, 0.801, 0.1 * 0.801);
  EXPECT_GT(r.angles.beta * kRadToDeg, -0.0070);
  EXPECT_LT(r.angles.beta * kRadToDeg, -0.0060);
}

// Section 3: Gauss-Newton on Phi' (8) over two orbital periods, N = 80, from the equilibrium (7),
// with the partials taken without the aerodynamic torque as the paper does. Printed result:
// gamma = 0.06, delta = 1.34, beta = -0.07 deg, omega = (-1.35e-5, 0.0655, 8.68e-6) deg/s.
// Measured: 0.052, 1.348, -0.067 deg, (-1.0e-5, 0.06547, 1.6e-5) deg/s in 7 iterations. The
// tolerances (0.02 deg, 1e-4 deg/s on omega2, 2e-5 deg/s on omega1,3) cover the printed digits
// and the unprinted ballistic coefficient. (With exact partials, aerodynamics included, the
// iteration settles elsewhere, near gamma = -1.4, delta = 2.1 deg: the paper's point is the
// fixed point of its approximate Gauss-Newton, not the exact minimum of Phi'.)
TEST(S0FullModel, PassiveSearchFindsThePrintedInitialConditions) {
  static const orbit::ForceModel forces(seed000_forces());
  FullModelSettings s;
  s.orbit_rate_rad_s = seed000_omega0();
  const PassiveSearchResult r = search_passive_mode(forces, s, testing::seed000_orbit(forces.mu()), {});
  RecordProperty("gamma_deg", std::to_string(r.angles.gamma * kRadToDeg));
  RecordProperty("delta_deg", std::to_string(r.angles.delta * kRadToDeg));
  RecordProperty("beta_deg", std::to_string(r.angles.beta * kRadToDeg));
  RecordProperty("omega_deg_s", std::to_string(r.omega[0] * kRadToDeg) + " " + std::to_string(r.omega[1] * kRadToDeg) + " " + std::to_string(r.omega[2] * kRadToDeg));
  RecordProperty("iterations", std::to_string(r.iterations));
  RecordProperty("phi", std::to_string(r.phi_history.front()) + " -> " + std::to_string(r.phi_history.back()));
  EXPECT_TRUE(r.converged);
  EXPECT_LT(r.phi_history.back(), r.phi_history.front());
  EXPECT_NEAR(r.angles.gamma * kRadToDeg, 0.06, 0.02);
  EXPECT_NEAR(r.angles.delta * kRadToDeg, 1.34, 0.02);
  EXPECT_NEAR(r.angles.beta * kRadToDeg, -0.07, 0.01);
  EXPECT_NEAR(r.omega[0] * kRadToDeg, -1.35e-5, 2e-5);
  EXPECT_NEAR(r.omega[1] * kRadToDeg, 0.0655, 1e-4);
  EXPECT_NEAR(r.omega[2] * kRadToDeg, 8.68e-6, 2e-5);
}

// Section 3, the paper's words read literally (issue 20's study, docs/data/seed000-sections-3-4/):
// "the variational equations, in which the terms of the aerodynamic torque were dropped" are
// those of the full motion, only their aerodynamic terms dropped. Of the variants swept (epoch
// UTC+3/UTC+4, C_D A/m 0.9e-3..3.6e-3, omega_0 printed or mean motion, three readings of the
// partials) this one alone brings five of the six printed cells within 10 %. Measured: 0.0615,
// 1.343, -0.0667 deg, (-1.308e-5, 0.06548, 6.43e-6) deg/s. Tolerance: 10 % of each printed value
// (the study's target); omega3 is not reached on the grid: 26 % below, checked to lie between
// 5e-6 and the printed 8.68e-6 deg/s so that a change of the search shows.
TEST(S0FullModel, PassiveSearchWithOnlyTheAerodynamicTermsDroppedReproducesFiveOfSixCells) {
  static const orbit::ForceModel forces(seed000_forces());
  FullModelSettings s;
  s.orbit_rate_rad_s = seed000_omega0();
  PassiveSearchSettings search;
  search.partials = PassiveSearchSettings::Partials::kFullMotionWithoutAeroTerms;
  const PassiveSearchResult r = search_passive_mode(forces, s, testing::seed000_orbit(forces.mu()), search);
  RecordProperty("gamma_deg", std::to_string(r.angles.gamma * kRadToDeg));
  RecordProperty("omega_deg_s", std::to_string(r.omega[0] * kRadToDeg) + " " + std::to_string(r.omega[2] * kRadToDeg));
  EXPECT_TRUE(r.converged);
  const auto within_10_percent = [](double value, double printed) { EXPECT_NEAR(value, printed, 0.1 * std::abs(printed)); };
  within_10_percent(r.angles.gamma * kRadToDeg, 0.06);
  within_10_percent(r.angles.delta * kRadToDeg, 1.34);
  within_10_percent(r.angles.beta * kRadToDeg, -0.07);
  within_10_percent(r.omega[0] * kRadToDeg, -1.35e-5);
  within_10_percent(r.omega[1] * kRadToDeg, 0.0655);
  EXPECT_GT(r.omega[2] * kRadToDeg, 5e-6);
  EXPECT_LT(r.omega[2] * kRadToDeg, 8.68e-6);
}

}  // namespace
}  // namespace orbitlab::attitude
