#include "engine/core/frames.h"

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <Eigen/LU>

#include "engine/core/constants.h"
#include "engine/environment/gravity.h"
#include "engine/integrate/rk4.h"
#include "engine/core/kepler.h"

namespace orbitlab::frames {
namespace {

using Eigen::Vector3d;

State leo_state() {
  kepler::Elements el;
  el.semi_major_axis_m = 6803137;
  el.eccentricity = 0.0037;
  el.inclination_rad = 63 * constants::kDegToRad;
  el.raan_rad = 164 * constants::kDegToRad;
  el.arg_perigee_rad = 53.5 * constants::kDegToRad;
  el.arg_latitude_rad = 0.3;
  const auto s = kepler::state_from_elements(el, constants::kEarthMu_m3_s2);
  return {s.r_m, s.v_m_s};
}

// Two-body propagation by RK4, 0.1 s steps: accurate to ~1e-9 m over seconds.
State propagate(const State& s, double dt) {
  using V6 = Eigen::Matrix<double, 6, 1>;
  V6 x;
  x << s.r, s.v;
  const auto f = [](double, const V6& y) {
    V6 d;
    d << y.tail<3>(), -constants::kEarthMu_m3_s2 / std::pow(y.head<3>().norm(), 3) * y.head<3>();
    return d;
  };
  x = integrate::rk4_advance(f, 0.0, x, dt, 0.1);
  return {x.head<3>(), x.tail<3>()};
}

TEST(Frames, RoundTripsAndOrthonormalAxes) {
  const State s = leo_state();
  const State other{s.r + Vector3d(120, -40, 300), s.v + Vector3d(0.1, 0.02, -0.05)};
  for (const RotatingFrame& f : {earth_fixed_frame(1.234), s0_orbital_frame(s), s1_orbital_frame(s)}) {
    EXPECT_LT((f.rotation * f.rotation.transpose() - Eigen::Matrix3d::Identity()).norm(), 1e-14);
    EXPECT_NEAR(f.rotation.determinant(), 1.0, 1e-14);
    const State back = f.to_parent(f.from_parent(other));
    EXPECT_LT((back.r - other.r).norm(), 1e-6);
    EXPECT_LT((back.v - other.v).norm(), 1e-12);
  }
}

TEST(Frames, OrbitalFramesPointWhereTheSeedsSay) {
  const State s = leo_state();
  const RotatingFrame f0 = s0_orbital_frame(s);
  const RotatingFrame f1 = s1_orbital_frame(s);
  // S0: X3 along the radius vector, X2 along the angular momentum, X1 ~ along the velocity.
  EXPECT_NEAR(f0.rotation.row(2).dot(s.r.normalized()), 1.0, 1e-15);
  EXPECT_NEAR(f0.rotation.row(1).dot(s.r.cross(s.v).normalized()), 1.0, 1e-15);
  EXPECT_GT(f0.rotation.row(0).dot(s.v.normalized()), 0.99);
  // S1: x radial, y toward the motion, z = x cross y.
  EXPECT_NEAR(f1.rotation.row(0).dot(s.r.normalized()), 1.0, 1e-15);
  EXPECT_GT(f1.rotation.row(1).dot(s.v.normalized()), 0.99);
  EXPECT_LT((Vector3d(f1.rotation.row(0).cross(f1.rotation.row(1))) - Vector3d(f1.rotation.row(2))).norm(), 1e-15);
}

// The velocity transform of the orbital frame is the time derivative of the transformed
// position: compare with a central difference of rho(t) = R(t)(r_c(t) - r_t(t)) for a chaser 5 km
// away. Both bodies fly two-body motion, so the frame's rate h/r^2 is exact.
TEST(Frames, S1RelativeVelocityIsTheDerivativeOfRelativePosition) {
  const State target = leo_state();
  const State chaser{target.r + Vector3d(3000, -2000, 1000), target.v + Vector3d(0.5, 1.0, -0.3)};
  const double h = 1.0;
  const auto rho_at = [&](double dt) {
    const State t = propagate(target, dt);
    const State c = propagate(chaser, dt);
    return s1_orbital_frame(t).from_parent(c);
  };
  const State now = rho_at(10.0);
  const Vector3d derivative = (rho_at(10.0 + h).r - rho_at(10.0 - h).r) / (2 * h);
  // Truncation of the central difference ~ rho''' h^2 / 6 ~ 1e-6 m/s here.
  EXPECT_LT((now.v - derivative).norm(), 1e-5);
}

TEST(Frames, EarthFixedVelocityRemovesTheEarthRotation) {
  // A point at rest on the equator in ECEF moves at omega_E * R eastward in ECI.
  const RotatingFrame ecef = earth_fixed_frame(0.7);
  const State fixed{Vector3d(constants::kEarthEquatorialRadius_m, 0, 0), Vector3d::Zero()};
  const State inertial = ecef.to_parent(fixed);
  EXPECT_NEAR(inertial.v.norm(), kEarthRotationRate_rad_s * constants::kEarthEquatorialRadius_m, 1e-9);
  EXPECT_NEAR(inertial.r.normalized().dot(Vector3d(std::cos(0.7), std::sin(0.7), 0)), 1.0, 1e-15);
  const Spherical geo = spherical_from_cartesian(Vector3d(0, 1, 1));
  EXPECT_NEAR(geo.latitude_rad, constants::kPi / 4, 1e-15);
  EXPECT_NEAR(geo.longitude_rad, constants::kPi / 2, 1e-15);
}

// Everywhere a density model or a ground track may ask: 1e-7 m in height (measured 2.2e-8 m,
// the rounding of 7e6 m numbers; the height alone takes one Bowring round, the same value to
// 1e-7 m) and 1e-14 rad in latitude (two rounds).
TEST(Geodesy, GeodeticRoundTripAndKnownPoints) {
  for (double lat = -90.0; lat <= 90.0; lat += 0.25) {
    for (double h : {-5e3, 0.0, 100e3, 400e3, 1000e3, 36000e3}) {
      const Geodetic g{lat * constants::kDegToRad, 1.1, h};
      const Vector3d r = ecef_from_geodetic(g);
      const Geodetic back = geodetic_from_ecef(r);
      ASSERT_NEAR(back.height_m, h, 1e-7) << lat << " " << h;
      ASSERT_NEAR(geodetic_height_m(r), h, 1e-7) << lat << " " << h;
      ASSERT_NEAR(back.latitude_rad, g.latitude_rad, 1e-14) << lat << " " << h;
      if (std::abs(lat) < 90) {
        ASSERT_NEAR(back.longitude_rad, 1.1, 1e-15);
      }
    }
  }
  // On the equator the height is above the equatorial radius, at a pole above the polar radius.
  EXPECT_NEAR(geodetic_from_ecef(Vector3d(6778137, 0, 0)).height_m, 400e3, 1e-6);
  EXPECT_NEAR(geodetic_from_ecef(Vector3d(0, 0, 6356752.314245 + 400e3)).height_m, 400e3, 1e-3);
}

}  // namespace
}  // namespace orbitlab::frames
