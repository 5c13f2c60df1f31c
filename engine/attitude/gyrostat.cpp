#include "engine/attitude/gyrostat.h"

#include <cmath>

#include <Eigen/Geometry>

#include "engine/core/constants.h"

namespace orbitlab::attitude {

using Eigen::Matrix3d;
using Eigen::Vector3d;

GyrostatParameters seed000_gyrostat() {
  const double a = constants::kEarthEquatorialRadius_m + 425e3;
  return {Vector3d(2600, 11100, 10900), std::sqrt(constants::kEarthMu_m3_s2 / (a * a * a))};
}

Matrix3d orbital_from_body(const Angles& q) {
  const double sg = std::sin(q.gamma), cg = std::cos(q.gamma);
  const double sd = std::sin(q.delta), cd = std::cos(q.delta);
  const double sb = std::sin(q.beta), cb = std::cos(q.beta);
  Matrix3d a;
  a(0, 0) = -sd * cb;
  a(0, 1) = cd * sg + sd * sb * cg;
  a(0, 2) = cd * cg - sd * sb * sg;
  a(1, 0) = sb;
  a(1, 1) = cb * cg;
  a(1, 2) = -cb * sg;
  a(2, 0) = -cd * cb;
  a(2, 1) = -sd * sg + cd * sb * cg;
  a(2, 2) = -sd * cg - cd * sb * sg;
  return a;
}

namespace {

Angles angles_of(const Vector9& x) { return {x[3], x[4], x[5]}; }

}  // namespace

Vector3d control_torque(const AttitudeControlLaw& law, const GyrostatParameters& p, const Vector9& x) {
  const Vector3d omega = x.head<3>();
  const Vector3d h = x.tail<3>();
  const Matrix3d a = orbital_from_body(angles_of(x));
  return law.torque({a, omega, h, p.inertia_kg_m2, p.orbit_rate_rad_s});
}

Vector9 simplified_derivative(const GyrostatParameters& p, const AttitudeControlLaw& law, const Vector9& x) {
  const Vector3d omega = x.head<3>();
  const Vector3d h = x.tail<3>();
  const Vector3d I = p.inertia_kg_m2;
  const double w0 = p.orbit_rate_rad_s;
  const double gamma = x[3], beta = x[5];
  const Matrix3d a = orbital_from_body(angles_of(x));
  const Vector3d E3 = a.row(2).transpose();
  const Vector3d m_grav = 3 * w0 * w0 * E3.cross(I.cwiseProduct(E3));
  const Vector3d m_c = law.drives_wheels() ? law.torque({a, omega, h, I, w0}) : Vector3d::Zero();

  Vector9 dx;
  dx.head<3>() = (m_grav + m_c - omega.cross(I.cwiseProduct(omega))).cwiseQuotient(I);  // (10)/(16)
  const double transverse = omega[1] * std::cos(gamma) - omega[2] * std::sin(gamma);
  dx[3] = omega[0] - std::tan(beta) * transverse;                                       // (4)
  dx[4] = transverse / std::cos(beta) - w0;
  dx[5] = omega[1] * std::sin(gamma) + omega[2] * std::cos(gamma);
  dx.tail<3>() = law.drives_wheels() ? Vector3d(h.cross(omega) - m_c) : Vector3d::Zero();  // (9)
  return dx;
}

Vector9 equilibrium_7(const GyrostatParameters& p) {
  Vector9 x = Vector9::Zero();
  x[1] = p.orbit_rate_rad_s;
  return x;
}

Vector9 equilibrium_20(const GyrostatParameters& p) {
  Vector9 x = Vector9::Zero();
  x[2] = -p.orbit_rate_rad_s;
  x[3] = constants::kPi / 2;
  x[4] = -constants::kPi / 2;
  return x;
}

}  // namespace orbitlab::attitude
