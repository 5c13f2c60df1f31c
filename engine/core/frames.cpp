#include "engine/core/frames.h"

#include <cmath>

#include <Eigen/Geometry>

namespace orbitlab::frames {

using Eigen::Matrix3d;
using Eigen::Vector3d;

State RotatingFrame::from_parent(const State& p) const {
  State f;
  f.r = rotation * (p.r - origin);
  f.v = rotation * (p.v - origin_velocity) - omega.cross(f.r);
  return f;
}

State RotatingFrame::to_parent(const State& f) const {
  State p;
  p.r = rotation.transpose() * f.r + origin;
  p.v = rotation.transpose() * (f.v + omega.cross(f.r)) + origin_velocity;
  return p;
}

RotatingFrame earth_fixed_frame(double theta) {
  RotatingFrame frame;
  frame.rotation = Eigen::AngleAxisd(-theta, Vector3d::UnitZ()).toRotationMatrix();
  frame.origin.setZero();
  frame.origin_velocity.setZero();
  frame.omega = Vector3d(0, 0, kEarthRotationRate_rad_s);
  return frame;
}

namespace {

// Axes (radial, along-track in plane, normal) and the orbital angular velocity |h|/r^2 about the
// normal, from the reference state. The radial axis turns at h/r^2 on any orbit; the slow turn of
// the plane itself under out-of-plane perturbations (J2: ~1e-3 of the rate) is not included, as
// in S1 (1.2), which uses omega_orb x rho for the velocity transform.
struct OrbitAxes {
  Vector3d radial, transverse, normal;
  double rate;
};

OrbitAxes orbit_axes(const State& s) {
  const Vector3d h = s.r.cross(s.v);
  OrbitAxes a;
  a.radial = s.r.normalized();
  a.normal = h.normalized();
  a.transverse = a.normal.cross(a.radial);
  a.rate = h.norm() / s.r.squaredNorm();
  return a;
}

}  // namespace

RotatingFrame s0_orbital_frame(const State& reference) {
  const OrbitAxes a = orbit_axes(reference);
  RotatingFrame frame;
  // X1 = X2 x X3 = normal x radial = transverse; X2 = normal; X3 = radial.
  frame.rotation.row(0) = a.transverse.transpose();
  frame.rotation.row(1) = a.normal.transpose();
  frame.rotation.row(2) = a.radial.transpose();
  frame.origin = reference.r;
  frame.origin_velocity = reference.v;
  frame.omega = Vector3d(0, a.rate, 0);  // about X2
  return frame;
}

RotatingFrame s1_orbital_frame(const State& reference) {
  const OrbitAxes a = orbit_axes(reference);
  RotatingFrame frame;
  frame.rotation.row(0) = a.radial.transpose();
  frame.rotation.row(1) = a.transverse.transpose();
  frame.rotation.row(2) = a.normal.transpose();
  frame.origin = reference.r;
  frame.origin_velocity = reference.v;
  frame.omega = Vector3d(0, 0, a.rate);  // about z
  return frame;
}

Spherical spherical_from_cartesian(const Vector3d& r) {
  return {std::atan2(r.z(), std::hypot(r.x(), r.y())), std::atan2(r.y(), r.x()), r.norm()};
}

namespace {
constexpr double kWgs84A_m = 6378137.0;
constexpr double kWgs84F = 1.0 / 298.257223563;
constexpr double kWgs84E2 = kWgs84F * (2 - kWgs84F);
}  // namespace

namespace {

// Bowring's formula (Survey Review 23, 1976) from the parametric latitude of the geocentric
// direction, tan(beta) = (a/b) z/p, carried as unnormalised (cos, sin) pairs: square roots
// only. One round is exact to 2e-8 m in height from 5 km below the surface to beyond GEO at
// every latitude; a second round takes the latitude to 1e-15 rad (checked against
// ecef_from_geodetic in the tests).
struct HeightAndLatitude {
  double height_m, sin_lat, cos_lat;
};

HeightAndLatitude geodetic_iteration(const Vector3d& r, int rounds) {
  constexpr double b = kWgs84A_m * (1 - kWgs84F);
  constexpr double second_e2 = kWgs84E2 / (1 - kWgs84E2);
  const double p = std::sqrt(r.x() * r.x() + r.y() * r.y());  // no overflow at any radius here
  double cos_beta = b * p, sin_beta = kWgs84A_m * r.z();  // unnormalised
  double s = 0, c = 1;
  for (int k = 0; k < rounds; ++k) {
    const double beta_length = 1.0 / std::sqrt(cos_beta * cos_beta + sin_beta * sin_beta);
    cos_beta *= beta_length, sin_beta *= beta_length;
    const double along_z = r.z() + second_e2 * b * sin_beta * sin_beta * sin_beta;
    const double along_p = p - kWgs84E2 * kWgs84A_m * cos_beta * cos_beta * cos_beta;
    const double lat_length = 1.0 / std::sqrt(along_p * along_p + along_z * along_z);
    s = along_z * lat_length, c = along_p * lat_length;
    cos_beta = c, sin_beta = (1 - kWgs84F) * s;  // tan(beta) = (1 - f) tan(lat)
  }
  // The distance along the normal: well conditioned at every latitude.
  return {p * c + r.z() * s - kWgs84A_m * std::sqrt(1 - kWgs84E2 * s * s), s, c};
}

}  // namespace

Geodetic geodetic_from_ecef(const Vector3d& r) {
  const HeightAndLatitude h = geodetic_iteration(r, 2);
  return {std::atan2(h.sin_lat, h.cos_lat), std::atan2(r.y(), r.x()), h.height_m};
}

double geodetic_height_m(const Vector3d& r) { return geodetic_iteration(r, 1).height_m; }

Vector3d ecef_from_geodetic(const Geodetic& g) {
  const double s = std::sin(g.latitude_rad), c = std::cos(g.latitude_rad);
  const double n = kWgs84A_m / std::sqrt(1 - kWgs84E2 * s * s);
  return Vector3d((n + g.height_m) * c * std::cos(g.longitude_rad),
                  (n + g.height_m) * c * std::sin(g.longitude_rad), (n * (1 - kWgs84E2) + g.height_m) * s);
}

}  // namespace orbitlab::frames
