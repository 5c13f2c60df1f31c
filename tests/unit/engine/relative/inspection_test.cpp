#include "engine/relative/inspection.h"

#include <cmath>

#include <gtest/gtest.h>

#include <Eigen/Geometry>

#include "engine/core/constants.h"
#include "engine/integrate/rk4.h"
#include "engine/orbit/force_model.h"

namespace orbitlab::relative {
namespace {

using Eigen::Matrix3d;
using Eigen::Vector3d;
using constants::kDegToRad;
constexpr double kMu = kS1EarthMu_m3_s2;

TargetOrbit leo(double e = 0, double theta_deg = 20) {
  TargetOrbit o;
  o.perigee_altitude_m = 500e3;
  o.eccentricity = e;
  o.inclination_rad = 51.6 * kDegToRad;
  o.raan_rad = 30 * kDegToRad;
  o.arg_perigee_rad = 10 * kDegToRad;
  o.arg_latitude_rad = theta_deg * kDegToRad;
  return o;
}

// S1 1.1: M0 from (Omega, i, theta), its row 3 read as (sin i sin Omega, -sin i cos Omega, cos i).
TEST(Osk, KeplerianTargetFrameMatchesS1M0) {
  const TargetOrbit o = leo(0.1, 75);
  const double W = o.raan_rad, i = o.inclination_rad, u = o.arg_latitude_rad;
  Matrix3d m0;
  m0 << std::cos(W) * std::cos(u) - std::sin(W) * std::cos(i) * std::sin(u),
      std::cos(u) * std::sin(W) + std::sin(u) * std::cos(i) * std::cos(W), std::sin(u) * std::sin(i),
      -std::sin(u) * std::cos(W) - std::cos(u) * std::cos(i) * std::sin(W),
      -std::sin(W) * std::sin(u) + std::cos(u) * std::cos(i) * std::cos(W), std::cos(u) * std::sin(i),
      std::sin(i) * std::sin(W), -std::sin(i) * std::cos(W), std::cos(i);
  EXPECT_LT((eci_to_osk(target_eci(o, kMu)) - m0).norm(), 1e-12);
}

TEST(Osk, RelativeStateRoundTripsThroughTheInertialFrame) {
  const frames::State target = target_eci(leo(0.05), kMu);
  const RelativeState rel{Vector3d(5000, -300, 120), Vector3d(0.3, -11.08, 0.02)};
  const RelativeState back = relative_in_osk(target, inspector_eci(target, rel));
  EXPECT_LT((back.rho_m - rel.rho_m).norm(), 1e-8);
  EXPECT_LT((back.rho_dot_m_s - rel.rho_dot_m_s).norm(), 1e-11);
}

TEST(Osk, TargetPolarStateMatchesItsInertialState) {
  const TargetOrbit o = leo(0.2, 100);
  const TargetPolar p = target_polar(o, kMu);
  const frames::State s = target_eci(o, kMu);
  EXPECT_NEAR(p.r_m, s.r.norm(), 1e-6);
  EXPECT_NEAR(p.r_dot_m_s, s.r.dot(s.v) / s.r.norm(), 1e-9);
  EXPECT_NEAR(p.theta_dot_rad_s, s.r.cross(s.v).norm() / s.r.squaredNorm(), 1e-15);
}

// Integrates a state with RK4 for `duration` in steps of `step`.
template <class State, class F>
State integrate(State s, const F& f, double duration, double step) {
  for (double t = 0; t < duration - 1e-9; t += step) s = integrate::rk4_step([&](double, const State& y) { return f(y); }, t, s, step);
  return s;
}

// (1.1) is exact in a central field: it agrees with the two spacecraft propagated apart in ECI
// (the methodology of 1.2 without perturbations) and converted into OSK.
TEST(RelativeModels, CentralFieldModelAgreesWithTwoInertialOrbits) {
  const TargetOrbit o = leo(0.1, 40);
  const TargetPolar p = target_polar(o, kMu);
  const RelativeState rel0{Vector3d(5000, 2000, 500), Vector3d(1.0, -11.0, 0.5)};
  const double period = 5400;  // about one revolution
  const CentralFieldState s = integrate(central_field_state(p, rel0),
                                        [](const CentralFieldState& y) { return central_field_derivative(y, kMu); },
                                        period, 1.0);
  const frames::State t0 = target_eci(o, kMu);
  const frames::State c0 = inspector_eci(t0, rel0);
  const auto two_body = [](const Eigen::Matrix<double, 6, 1>& y) {
    Eigen::Matrix<double, 6, 1> d;
    d << y.tail<3>(), -kMu * y.head<3>() / std::pow(y.head<3>().norm(), 3);
    return d;
  };
  Eigen::Matrix<double, 6, 1> tt, cc;
  tt << t0.r, t0.v;
  cc << c0.r, c0.v;
  tt = integrate(tt, two_body, period, 1.0);
  cc = integrate(cc, two_body, period, 1.0);
  const RelativeState rel = relative_in_osk({tt.head<3>(), tt.tail<3>()}, {cc.head<3>(), cc.tail<3>()});
  EXPECT_LT((rel.rho_m - s.head<3>()).norm(), 1e-3);  // 1 mm after one orbit: both RK4 at 1 s
  EXPECT_LT((rel.rho_dot_m_s - s.segment<3>(3)).norm(), 1e-6);
}

// HCW is (1.1) linearised: for 100 m separations on a circular orbit the two agree to about
// rho^2 / r (~1e-3 m) over an orbit, and disagree by far more at 10 km.
TEST(RelativeModels, HcwApproximatesTheNonlinearModelForSmallSeparations) {
  const TargetPolar p = target_polar(leo(0), kMu);
  const double n = p.theta_dot_rad_s, period = 2 * constants::kPi / n;
  const auto difference = [&](double scale) {
    const RelativeState rel0{scale * Vector3d(1, 0.5, 0.2), scale * Vector3d(0, -2 * n, 0.001 * n)};
    const CentralFieldState s = integrate(central_field_state(p, rel0),
                                          [](const CentralFieldState& y) { return central_field_derivative(y, kMu); },
                                          period, 2.0);
    HcwState h;
    h << rel0.rho_m, rel0.rho_dot_m_s;
    h = integrate(h, [n](const HcwState& y) { return hcw_derivative(y, n); }, period, 2.0);
    return (h.head<3>() - s.head<3>()).norm() / scale;
  };
  EXPECT_LT(difference(100), 1e-4);
  EXPECT_GT(difference(10000), 10 * difference(100));
}

// (1.3) without drag or control is the planar (1.1) about a circular target.
TEST(RelativeModels, PlanarDragModelWithoutDragIsThePlanarCentralField) {
  const TargetPolar p = target_polar(leo(0), kMu);
  const Eigen::Vector4d s(3000, -1500, 0.8, -6.5);
  const Eigen::Vector4d planar = planar_drag_derivative(s, p.r_m, p.theta_dot_rad_s, 0, Eigen::Vector2d::Zero());
  const CentralFieldState full = central_field_derivative(
      central_field_state(p, {Vector3d(s[0], s[1], 0), Vector3d(s[2], s[3], 0)}), kMu);
  EXPECT_NEAR(planar[2], full[3], 1e-12);
  EXPECT_NEAR(planar[3], full[4], 1e-12);
  const Eigen::Vector4d with = planar_drag_derivative(s, p.r_m, p.theta_dot_rad_s, -8.6e-6, Eigen::Vector2d(1e-5, 2e-5));
  EXPECT_NEAR(with[2] - planar[2], 1e-5, 1e-15);
  EXPECT_NEAR(with[3] - planar[3], -8.6e-6 + 2e-5, 1e-15);
}

// (2.8) equalises the energies (1.4), so the relative orbit closes after one target period in a
// central field, on circular and elliptic targets; the Hill velocity (2.9) drifts.
TEST(NominalDesign, EnergyMatchedVelocityClosesTheTrajectoryAndHillsDrifts) {
  for (double e : {0.0, 0.05, 0.3}) {
    const TargetOrbit o = leo(e, 20);
    const TargetPolar p = target_polar(o, kMu);
    const Vector3d rho0(5000, 1000, 300);
    const RelativeState matched{rho0, energy_matched_velocity(p, rho0, 0.2, kMu)};
    EXPECT_NEAR(inspector_energy(p, matched, kMu), target_energy(p, kMu), 1e-7) << e;
    const double a = (o.earth_radius_m + o.perigee_altitude_m) / (1 - e);
    const double period = 2 * constants::kPi * std::sqrt(a * a * a / kMu);
    const auto after_one_period = [&](const RelativeState& rel) {
      // Integrate to the period in 1 s steps plus a final partial step.
      CentralFieldState s = central_field_state(p, rel);
      const auto f = [](double, const CentralFieldState& y) { return central_field_derivative(y, kMu); };
      double t = 0;
      while (t < period) {
        const double h = std::min(1.0, period - t);
        s = integrate::rk4_step(f, t, s, h);
        t += h;
      }
      return Vector3d(s.head<3>());
    };
    EXPECT_LT((after_one_period(matched) - rho0).norm(), 0.05) << e;
    const RelativeState hill{rho0, hill_velocity(p, rho0)};
    EXPECT_GT((after_one_period(hill) - rho0).norm(), 10.0) << e;
  }
}

TEST(NominalDesign, NoEnergyMatchedVelocityFarAboveTheTarget) {
  const TargetPolar p = target_polar(leo(0), kMu);
  // Beyond r + x = 2a the potential alone exceeds the target's energy.
  EXPECT_THROW(energy_matched_velocity(p, Vector3d(1.01 * p.r_m, 0, 0), 0, kMu), std::domain_error);
  EXPECT_NO_THROW(energy_matched_velocity(p, Vector3d(0.99 * p.r_m, 0, 0), 0, kMu));
}

TEST(NominalDesign, CriticalArgumentsOfLatitudeExistOnlyForSteepEnoughOrbits) {
  EXPECT_TRUE(critical_arguments_of_latitude(30 * kDegToRad).empty());
  EXPECT_EQ(critical_arguments_of_latitude(35.27 * kDegToRad).size(), 4u);
  const auto at90 = critical_arguments_of_latitude(90 * kDegToRad);
  ASSERT_EQ(at90.size(), 4u);
  for (double theta : at90) EXPECT_NEAR(std::pow(std::sin(theta), 2), 1.0 / 3, 1e-12);
}

}  // namespace
}  // namespace orbitlab::relative
