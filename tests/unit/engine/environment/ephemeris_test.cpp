#include "engine/environment/ephemeris.h"

#include <cmath>

#include <gtest/gtest.h>

#include "engine/integrate/rk4.h"

#include "engine/core/constants.h"

namespace orbitlab::environment {
namespace {

using constants::kRadToDeg;

double wrap_deg(double rad) {
  const double deg = std::fmod(rad * kRadToDeg, 360.0);
  return deg < 0 ? deg + 360.0 : deg;
}

time::JulianDate jd(double value) { return time::JulianDate::normalised(std::floor(value), value - std::floor(value)); }

// shared/data README section 4 (values computed from the series, "of date"), with Meeus
// examples 47.a (Moon, 1992-04-12 0h TT: lambda 133.162655, beta -3.229126, 368409.7 km) and
// 25.a (Sun, 1992-10-13 0h TT: 199.90988 geometric, 0.99766 AU). The series' own values are
// matched to their printed digits; the comparison with Meeus uses the series' stated accuracy.
TEST(Ephemeris, MoonMatchesTheSeriesAndMeeusExample47a) {
  const EclipticPosition moon = moon_ecliptic(jd(2448724.5));
  EXPECT_NEAR(wrap_deg(moon.longitude_rad), 133.15740, 1e-5);
  EXPECT_NEAR(moon.latitude_rad * kRadToDeg, -3.22691, 1e-5);
  EXPECT_NEAR(moon.distance_m / 1e3, 368461.0, 0.1);
  EXPECT_NEAR(wrap_deg(moon.longitude_rad), 133.162655, 20.0 / 3600);  // 20" (M&G: a few ')
  EXPECT_NEAR(moon.latitude_rad * kRadToDeg, -3.229126, 10.0 / 3600);
  EXPECT_NEAR(moon.distance_m / 1e3, 368409.7, 100.0);
}

TEST(Ephemeris, SunMatchesTheSeriesAndMeeusExample25a) {
  const EclipticPosition sun = sun_ecliptic(jd(2448908.5));
  EXPECT_NEAR(wrap_deg(sun.longitude_rad), 199.93260, 1e-5);
  EXPECT_NEAR(sun.distance_m / 1e3, 149248452, 1.0);
  EXPECT_NEAR(wrap_deg(sun.longitude_rad), 199.90988, 100.0 / 3600);  // 82" found, M&G ~1'
  EXPECT_NEAR(sun.distance_m / constants::kAstronomicalUnit_m, 0.99766, 2e-4);
}

// EME2000 vectors at J2000.0 (README section 4): of date = J2000 at T = 0.
TEST(Ephemeris, EquatorialVectorsAtJ2000) {
  const Eigen::Vector3d moon = moon_position_eci(jd(2451545.0)) / 1e3;
  const Eigen::Vector3d sun = sun_position_eci(jd(2451545.0)) / 1e3;
  EXPECT_LT((moon - Eigen::Vector3d(-291490.8, -266631.6, -76099.2)).norm(), 0.5);
  EXPECT_LT((sun - Eigen::Vector3d(26507201, -132753639, -57555747)).norm(), 5.0);
}

// S1's two-body Moon starts on the series' position and stays a bound lunar orbit: perigee and
// apogee of the 2023 orbit lie between 356,000 and 407,000 km, and one day on it stays within
// 1 % of the series (the real Moon's perturbations act slowly; over a month the osculating
// period, not the sidereal one, governs the two-body orbit).
TEST(TwoBodyMoon, StartsOnTheSeriesAndKeepsALunarOrbit) {
  const TwoBodyMoon moon;
  const time::JulianDate t0 = moon.reference_epoch_tt();
  EXPECT_LT((moon.position_eci(t0) - moon_position_eci(t0)).norm(), 1e-3);
  for (int day = 0; day <= 60; ++day) {
    const double r = moon.position_eci(t0.plus_seconds(day * 86400.0)).norm();
    EXPECT_GT(r, 3.50e8) << day;
    EXPECT_LT(r, 4.10e8) << day;
  }
  const time::JulianDate t1 = t0.plus_seconds(86400);
  EXPECT_LT((moon.position_eci(t1) - moon_position_eci(t1)).norm(), 0.01 * moon_position_eci(t1).norm());
}

// The state the passive-flight model integrates the Moon from (S1's (1.2) carries it in the
// state): its velocity is the derivative of the positions, and RK4 at 10 s for 70 days from it
// stays on the Kepler solution to 1 m.
TEST(TwoBodyMoon, StateIntegratedByRk4FollowsTheKeplerSolution) {
  const TwoBodyMoon moon;
  const time::JulianDate t0 = moon.reference_epoch_tt().plus_seconds(3 * 86400.0);
  const kepler::CartesianState s0 = moon.state_eci(t0);
  const Eigen::Vector3d fd = (moon.position_eci(t0.plus_seconds(1)) - moon.position_eci(t0.plus_seconds(-1))) / 2;
  EXPECT_LT((s0.v_m_s - fd).norm(), 1e-6);
  using State = Eigen::Matrix<double, 6, 1>;
  State y;
  y << s0.r_m, s0.v_m_s;
  const auto f = [](double, const State& x) {
    State d;
    d << x.tail<3>(), -kEarthMoonMu_m3_s2 * x.head<3>() / std::pow(x.head<3>().norm(), 3);
    return d;
  };
  y = integrate::rk4_advance(f, 0.0, y, 70 * 86400.0, 10.0);
  EXPECT_LT((y.head<3>() - moon.position_eci(t0.plus_seconds(70 * 86400.0))).norm(), 1.0);
}

// Direct minus indirect: zero at the geocentre, and for |r| << |r_b| the tidal field
// mu_b/|r_b|^3 (3 (r.u) u - r), to first order in |r|/|r_b| (here 1e-3).
TEST(ThirdBody, VanishesAtTheGeocentreAndTendsToTheTidalField) {
  const Eigen::Vector3d moon(-291490.8e3, -266631.6e3, -76099.2e3);
  EXPECT_LT(third_body_acceleration(kMoonMu_m3_s2, moon, Eigen::Vector3d::Zero()).norm(), 1e-25);
  const Eigen::Vector3d r = 4e-4 * Eigen::Vector3d(1, -2, 2).normalized() * moon.norm();
  const Eigen::Vector3d u = moon.normalized();
  const Eigen::Vector3d tidal = kMoonMu_m3_s2 / std::pow(moon.norm(), 3) * (3 * r.dot(u) * u - r);
  EXPECT_LT((third_body_acceleration(kMoonMu_m3_s2, moon, r) - tidal).norm(), 2e-3 * tidal.norm());
}

}  // namespace
}  // namespace orbitlab::environment
