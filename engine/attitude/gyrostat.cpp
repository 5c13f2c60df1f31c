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

Vector3d control_torque(ControlLaw law, const ControlGains& k, const GyrostatParameters& p,
                        const Vector9& x) {
  const Vector3d omega = x.head<3>();
  const Vector3d h = x.tail<3>();
  const Vector3d I = p.inertia_kg_m2;
  const double w0 = p.orbit_rate_rad_s;
  const Matrix3d a = orbital_from_body(angles_of(x));
  // E_i in body axes is row i of A (a_ij = E_i . e_j).
  const Vector3d E2 = a.row(1).transpose(), E3 = a.row(2).transpose();
  const Vector3d e1 = Vector3d::UnitX(), e2 = Vector3d::UnitY(), e3 = Vector3d::UnitZ();
  switch (law) {
    case ControlLaw::kPassive:
      return Vector3d::Zero();
    case ControlLaw::kLaw15:
      return k.xi * k.xi * I.cwiseProduct(e2.cross(E2) + E3.cross(e1)) -
             2 * k.xi * I.cwiseProduct(omega - w0 * E2);
    case ControlLaw::kLaw17:
      return k.k_h.cwiseProduct(h) - k.k_omega.cwiseProduct(omega - w0 * e2);
    case ControlLaw::kLaw19:
      return k.k_a.cwiseProduct(e2.cross(E3) + E2.cross(e3)) -
             k.k_omega.cwiseProduct(omega - w0 * E2) + k.k_h.cwiseProduct(h);
  }
  return Vector3d::Zero();
}

Vector9 simplified_derivative(const GyrostatParameters& p, ControlLaw law, const ControlGains& k,
                              const Vector9& x) {
  const Vector3d omega = x.head<3>();
  const Vector3d h = x.tail<3>();
  const Vector3d I = p.inertia_kg_m2;
  const double w0 = p.orbit_rate_rad_s;
  const double gamma = x[3], beta = x[5];
  const Matrix3d a = orbital_from_body(angles_of(x));
  const Vector3d E3 = a.row(2).transpose();
  const Vector3d m_grav = 3 * w0 * w0 * E3.cross(I.cwiseProduct(E3));
  const Vector3d m_c = law == ControlLaw::kPassive ? Vector3d::Zero() : control_torque(law, k, p, x);

  Vector9 dx;
  dx.head<3>() = (m_grav + m_c - omega.cross(I.cwiseProduct(omega))).cwiseQuotient(I);  // (10)/(16)
  const double transverse = omega[1] * std::cos(gamma) - omega[2] * std::sin(gamma);
  dx[3] = omega[0] - std::tan(beta) * transverse;                                       // (4)
  dx[4] = transverse / std::cos(beta) - w0;
  dx[5] = omega[1] * std::sin(gamma) + omega[2] * std::cos(gamma);
  dx.tail<3>() = law == ControlLaw::kPassive ? Vector3d::Zero() : Vector3d(h.cross(omega) - m_c);  // (9)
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
