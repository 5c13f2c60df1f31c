#include "engine/relative/perturbations.h"

#include <cmath>

#include <gtest/gtest.h>

#include "engine/environment/ephemeris.h"
#include "tests/support/seed001_orbits.h"

namespace orbitlab::relative {
namespace {

using Eigen::Vector3d;

orbit::ForceModel field(orbit::ForceModelSettings::Gravity gravity, bool moon) {
  orbit::ForceModelSettings s;
  s.gravity = gravity;
  s.moon = moon;
  s.moon_ephemeris = orbit::ForceModelSettings::MoonEphemeris::kTwoBodyS1;
  s.epoch_utc = time::julian_date(time::parse_iso8601("2023-01-30T00:00:00Z"));
  return orbit::ForceModel(s);
}

RelativeState matched(const TargetOrbit& o, const Vector3d& rho) {
  return {rho, energy_matched_velocity(target_polar(o, kS1EarthMu_m3_s2), rho, 0, kS1EarthMu_m3_s2)};
}

TEST(Perturbations, DifferentialDragIsDensityTimesCircularSpeedSquaredTimesDeltaSigma) {
  const double r = kS1EarthRadius_m + 400e3;
  const double p = differential_drag_m_s2(6.0e-12, 0.0242, r, kS1EarthMu_m3_s2);
  // 6e-12 * (398600.4418e9 / 6771e3) * 0.0242 = 8.548e-6: physics.md's "about 8.6e-6 m/s^2" for
  // the chapter-4 case.
  EXPECT_NEAR(p, 8.548e-6, 0.001e-6);
  EXPECT_DOUBLE_EQ(differential_drag_m_s2(6.0e-12, 2 * 0.0242, r, kS1EarthMu_m3_s2), 2 * p);
}

// Under a constant along-track force f the HCW ellipse centre moves as c_x = 2 f t / n,
// c_y = -3/2 f t^2 (from x'' - 2n y' - 3n^2 x = 0, y'' + 2n x' = f): t* solves
// |c(t)| = 0.05 rho_max. (1.3) is nonlinear but at 500 m the two agree to a fraction of a per cent.
TEST(Perturbations, PlanarDragTStarMatchesTheHcwCentreDrift) {
  const double r = kS1EarthRadius_m + 400e3, mu = kS1EarthMu_m3_s2;
  const double n = std::sqrt(mu / (r * r * r));
  const TargetPolar target{r, 0, 0, n};
  const Vector3d rho(500, 0, 0);
  const Vector3d v = energy_matched_velocity(target, rho, 0, mu);
  const Eigen::Vector4d start(rho.x(), rho.y(), v.x(), v.y());
  for (const double f : {1e-6, -1e-7}) {
    const PlanarDragFlightResult res = run_planar_drag_flight(r, mu, start, f, 0.05, 1.0, 30 * 86400.0);
    ASSERT_TRUE(res.t_star_s.has_value());
    EXPECT_NEAR(res.rho_max_m, 1000, 1);
    const auto drift = [&](double t) { return std::hypot(2 * f * t / n, 1.5 * f * t * t); };
    double lo = 0, hi = 30 * 86400.0;
    for (int k = 0; k < 200; ++k) ((drift(0.5 * (lo + hi)) < 0.05 * res.rho_max_m) ? lo : hi) = 0.5 * (lo + hi);
    EXPECT_NEAR(*res.t_star_s / lo, 1.0, 5e-3) << "f = " << f;
  }
  // Without drag the energy-matched trajectory keeps its centre.
  const PlanarDragFlightResult calm = run_planar_drag_flight(r, mu, start, 0, 0.05, 10.0, 10 * 86400.0);
  EXPECT_FALSE(calm.t_star_s.has_value());
  EXPECT_LT(calm.max_deformation, 1e-3);
}

// The differential accelerations are linear in the separation for these sizes; the Moon's tidal
// acceleration lies between mu_M rho / d^3 and 2 mu_M rho / d^3 (the tidal tensor's eigenvalues).
TEST(Perturbations, MeanDifferentialAccelerationsScaleWithSizeAndMatchTheTidalBound) {
  const orbit::ForceModel j2 = field(orbit::ForceModelSettings::Gravity::kJ2, false);
  const orbit::ForceModel moon = field(orbit::ForceModelSettings::Gravity::kPointMass, true);
  const TargetOrbit o = testing::s1_circular_500km(0);
  const MeanDifferentialAccelerations small = mean_differential_accelerations(j2, moon, o, matched(o, {500, 0, 0}), 10);
  const MeanDifferentialAccelerations large = mean_differential_accelerations(j2, moon, o, matched(o, {5000, 0, 0}), 10);
  EXPECT_NEAR(large.j2_m_s2 / small.j2_m_s2, 10, 0.01);
  EXPECT_NEAR(large.moon_m_s2 / small.moon_m_s2, 10, 0.01);
  // The J2 gradient: of order 3 J2 mu R^2 / r^5 per metre (a few 1e-9 s^-2), times the mean
  // distance of the 1 km ellipse (about 790 m).
  EXPECT_GT(small.j2_m_s2, 1e-6);
  EXPECT_LT(small.j2_m_s2, 1e-5);
  const environment::TwoBodyMoon s1_moon;
  const double d = s1_moon.state_eci(j2.tt_at(0)).r_m.norm();
  const double unit = environment::kMoonMu_m3_s2 * 790 / std::pow(d, 3);
  EXPECT_GT(small.moon_m_s2, 0.9 * unit);
  EXPECT_LT(small.moon_m_s2, 2.1 * unit);
}

}  // namespace
}  // namespace orbitlab::relative
