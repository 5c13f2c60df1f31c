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

}  // namespace orbitlab::frames
