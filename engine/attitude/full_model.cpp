#include "engine/attitude/full_model.h"

#include <cmath>

#include <Eigen/Geometry>

#include "engine/core/constants.h"

namespace orbitlab::attitude {

using Eigen::Matrix3d;
using Eigen::Vector3d;

namespace {

const Vector3d kEarthRate(0, 0, frames::kEarthRotationRate_rad_s);

// B (body -> Greenwich) from the rotational state: rows b1, b2 and their cross product.
Matrix3d b_of(const Vector12& y) {
  Matrix3d b;
  b.row(0) = y.segment<3>(3).transpose();
  b.row(1) = y.segment<3>(6).transpose();
  b.row(2) = y.segment<3>(3).cross(y.segment<3>(6)).transpose();
  return b;
}

Vector12 rotational(const Vector18& x) { return x.tail<12>(); }

}  // namespace

FullModel::FullModel(const orbit::ForceModel& forces, FullModelSettings settings, ControlLaw law)
    : forces_(forces), settings_(std::move(settings)) {
  a0_ = orbital_from_body(settings_.reference_a0.value_or(Angles{0, 0, 0}));
  law_ = make_control_law(law, settings_.gains, a0_);
}

Matrix3d FullModel::orbital_to_greenwich(const Vector3d& r, const Vector3d& v) {
  const Vector3d v_abs = v + kEarthRate.cross(r);
  Matrix3d c;
  c.col(2) = r.normalized();
  c.col(1) = r.cross(v_abs).normalized();
  c.col(0) = c.col(1).cross(c.col(2));
  return c;
}

Matrix3d FullModel::attitude_matrix(const Vector18& x) {
  return orbital_to_greenwich(x.segment<3>(0), x.segment<3>(3)).transpose() * b_of(rotational(x));
}

Matrix3d FullModel::body_to_inertial(double t, const Vector18& x) const {
  return body_to_inertial(t, rotational(x));
}

Matrix3d FullModel::body_to_inertial(double t, const Vector12& y) const {
  return forces_.eci_to_ecef(t).transpose() * b_of(y);
}

Angles FullModel::angles_from(const Matrix3d& a) {
  // a21 = sin(beta), a22 = cos(beta) cos(gamma), a23 = -cos(beta) sin(gamma),
  // a11 = -sin(delta) cos(beta), a31 = -cos(delta) cos(beta)  (S0 section 2).
  return {std::atan2(-a(1, 2), a(1, 1)), std::atan2(-a(0, 0), -a(2, 0)),
          std::asin(std::clamp(a(1, 0), -1.0, 1.0))};
}

Vector18 FullModel::initial_state(const frames::State& eci, const Matrix3d& a, const Vector3d& omega,
                                  const Vector3d& h) const {
  const Matrix3d m = forces_.eci_to_ecef(0);
  const Vector3d r = m * eci.r;
  const Vector3d v = m * eci.v - kEarthRate.cross(r);
  const Matrix3d b = orbital_to_greenwich(r, v) * a;  // B = C A
  Vector18 x;
  x << r, v, omega, b.row(0).transpose(), b.row(1).transpose(), h;
  return x;
}

Vector18 FullModel::initial_state(const frames::State& eci, const Angles& angles,
                                  const Vector3d& omega, const Vector3d& h) const {
  return initial_state(eci, orbital_from_body(angles), omega, h);
}

Vector3d FullModel::control(const Matrix3d& a, const Vector3d& omega, const Vector3d& h) const {
  return law_->torque({a, omega, h, settings_.inertia_kg_m2, settings_.orbit_rate_rad_s});
}

FullModelOutputs FullModel::outputs(double t, const Vector18& x) const {
  const Vector3d r = x.segment<3>(0);
  return outputs(t, x, settings_.aerodynamic_torque ? forces_.density_ecef(t, r) : 0.0);
}

FullModelOutputs FullModel::outputs(double /*t*/, const Vector18& x, double rho) const {
  return outputs(OrbitPoint{x.segment<3>(0), x.segment<3>(3), rho}, rotational(x));
}

OrbitPoint FullModel::orbit_point(double t, const Vector3d& r, const Vector3d& v) const {
  return {r, v, forces_.density_ecef(t, r)};
}

FullModelOutputs FullModel::outputs(const OrbitPoint& orbit, const Vector12& y) const {
  FullModelOutputs out = torques(orbit, y);
  out.angles = angles_from(orbital_to_greenwich(orbit.r, orbit.v).transpose() * b_of(y));
  return out;
}

// The torques and rates of outputs(), without the angles (the derivative needs no angles: the
// laws read the matrix A).
FullModelOutputs FullModel::torques(const OrbitPoint& orbit, const Vector12& y) const {
  const Vector3d& r = orbit.r;
  const Vector3d omega = y.segment<3>(0), h = y.segment<3>(9);
  const Vector3d I = settings_.inertia_kg_m2;
  const Matrix3d b = b_of(y);
  const Matrix3d a = orbital_to_greenwich(r, orbit.v).transpose() * b;  // A = C^T B
  const Vector3d r_body = b.transpose() * r;
  const Vector3d v_body = b.transpose() * orbit.v;  // relative to the co-rotating atmosphere

  FullModelOutputs out;
  out.omega = omega;
  out.h = h;
  const double r2 = r.squaredNorm();
  const double r5 = r2 * r2 * std::sqrt(r2);
  out.gravity_torque = 3 * forces_.mu() / r5 * r_body.cross(I.cwiseProduct(r_body));  // (1)
  // (1): rho p (0, v3, -v2), p = pi R^2 x_c |v1| + S_b x_b |v2| + 2 R L x_c sqrt(v2^2 + v3^2).
  const SpacecraftShape& s = settings_.shape;
  const double p = constants::kPi * s.radius_m * s.radius_m * s.body_centre_m * std::abs(v_body[0]) +
                   s.panel_area_m2 * s.panel_centre_m * std::abs(v_body[1]) +
                   2 * s.radius_m * s.length_m * s.body_centre_m *
                       std::sqrt(v_body[1] * v_body[1] + v_body[2] * v_body[2]);
  const double rho = settings_.aerodynamic_torque ? orbit.density : 0.0;
  out.aero_torque = rho * p * Vector3d(0, v_body[2], -v_body[1]);

  Vector3d m = control(a, omega, h);
  const WheelLimits& lim = settings_.limits;
  if (lim.max_torque_n_m) m = m.cwiseMax(-*lim.max_torque_n_m).cwiseMin(*lim.max_torque_n_m);
  if (lim.max_momentum_n_m_s) {
    // A saturated wheel takes no torque that would drive it further (9): h' = (H x omega)_i - m_i.
    const Vector3d gyroscopic = h.cross(omega);
    for (int i = 0; i < 3; ++i) {
      const double h_dot = gyroscopic[i] - m[i];
      if (std::abs(h[i]) >= *lim.max_momentum_n_m_s && h_dot * h[i] > 0) m[i] = gyroscopic[i];
    }
  }
  out.control_torque = m;
  return out;
}

Vector12 FullModel::attitude_derivative(const OrbitPoint& orbit, const Vector12& y) const {
  const Vector3d omega = y.segment<3>(0), h = y.segment<3>(9);
  const Vector3d I = settings_.inertia_kg_m2;
  const FullModelOutputs o = torques(orbit, y);

  Vector12 dy;
  // (10): I omega' + omega x I omega = M_grav + M_aero + M_c.
  dy.segment<3>(0) = (o.gravity_torque + o.aero_torque + o.control_torque -
                      omega.cross(I.cwiseProduct(omega)))
                         .cwiseQuotient(I);
  // (2): B' = B [omega]x - [w_E]x B, first two rows: row_i(B [omega]x) = b_i x omega, and
  // [w_E]x B has rows (-w_E b2, w_E b1, 0).
  const Vector3d b1 = y.segment<3>(3), b2 = y.segment<3>(6);
  const double w = kEarthRate[2];
  dy.segment<3>(3) = b1.cross(omega) + w * b2;
  dy.segment<3>(6) = b2.cross(omega) - w * b1;
  // (9): H' = H x omega - M_c.
  dy.segment<3>(9) = h.cross(omega) - o.control_torque;
  return dy;
}

Vector18 FullModel::derivative(double t, const Vector18& x) const {
  const Vector3d r = x.segment<3>(0), v = x.segment<3>(3);
  // One density evaluation serves both the drag and the aerodynamic torque.
  const double rho = forces_.density_ecef(t, r);
  Vector18 dx;
  dx.segment<3>(0) = v;
  dx.segment<3>(3) = forces_.greenwich_acceleration(t, r, v, rho);
  dx.tail<12>() = attitude_derivative({r, v, rho}, rotational(x));
  return dx;
}

void FullModel::orthonormalise(Vector12& y) {
  Vector3d b1 = y.segment<3>(3).normalized();
  Vector3d b2 = y.segment<3>(6);
  b2 = (b2 - b1.dot(b2) * b1).normalized();
  y.segment<3>(3) = b1;
  y.segment<3>(6) = b2;
}

void FullModel::orthonormalise(Vector18& x) {
  Vector12 y = rotational(x);
  orthonormalise(y);
  x.tail<12>() = y;
}

}  // namespace orbitlab::attitude
