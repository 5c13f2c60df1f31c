#include "engine/attitude/passive_search.h"

#include <cmath>

#include <Eigen/Dense>
#include <unsupported/Eigen/AutoDiff>

#include "engine/core/constants.h"
#include "engine/integrate/rk4.h"

namespace orbitlab::attitude {

namespace {

using Eigen::Matrix3d;
using Eigen::Vector3d;
using Params = Eigen::Matrix<double, 6, 1>;
using Vector9 = Eigen::Matrix<double, 9, 1>;
using Dual = Eigen::AutoDiffScalar<Vector9>;
using Sensitivity = Eigen::Matrix<double, 9, 6>;

Matrix3d cross_matrix(const Vector3d& v) {
  return (Matrix3d() << 0, -v[2], v[1], v[2], 0, -v[0], -v[1], v[0], 0).finished();
}

// The rotational part of the passive full model, y = (omega, b1, b2), with the orbit (r, v in
// the Greenwich frame) and the density given: (10) with the gravity-gradient torque of (1) and,
// when rho > 0, the aerodynamic torque, and the Poisson equations (2). Mirrors
// FullModel::derivative; a test checks the two agree.
template <class T>
Eigen::Matrix<T, 9, 1> rotation_rhs(const Eigen::Matrix<T, 9, 1>& y, const Vector3d& r, const Vector3d& v,
                                    double rho, const FullModelSettings& settings, double mu) {
  using V3 = Eigen::Matrix<T, 3, 1>;
  const V3 omega = y.template segment<3>(0), b1 = y.template segment<3>(3), b2 = y.template segment<3>(6);
  const V3 b3 = b1.cross(b2);
  const V3 inertia = settings.inertia_kg_m2.template cast<T>();
  // r_body = B^T r: B has the rows b1, b2, b3.
  const V3 r_body = b1 * T(r[0]) + b2 * T(r[1]) + b3 * T(r[2]);
  V3 torque = T(3 * mu / std::pow(r.norm(), 5)) * r_body.cross(inertia.cwiseProduct(r_body));
  if (rho > 0) {
    using std::abs;
    using std::sqrt;
    const V3 v_body = b1 * T(v[0]) + b2 * T(v[1]) + b3 * T(v[2]);
    const SpacecraftShape& s = settings.shape;
    const T p = T(constants::kPi * s.radius_m * s.radius_m * s.body_centre_m) * abs(v_body[0]) +
                T(s.panel_area_m2 * s.panel_centre_m) * abs(v_body[1]) +
                T(2 * s.radius_m * s.length_m * s.body_centre_m) * sqrt(v_body[1] * v_body[1] + v_body[2] * v_body[2]);
    torque += T(rho) * p * V3(T(0), v_body[2], -v_body[1]);
  }
  const T earth_rate(frames::kEarthRotationRate_rad_s);
  Eigen::Matrix<T, 9, 1> dy;
  dy.template segment<3>(0) = (torque - omega.cross(inertia.cwiseProduct(omega))).cwiseQuotient(inertia);
  dy.template segment<3>(3) = b1.cross(omega) + earth_rate * b2;  // (2): rows of B [omega]x - [w_E]x B
  dy.template segment<3>(6) = b2.cross(omega) - earth_rate * b1;
  return dy;
}

Eigen::Matrix<double, 9, 9> rotation_jacobian(const Vector9& y, const Vector3d& r, const Vector3d& v, double rho,
                                              const FullModelSettings& settings, double mu) {
  Eigen::Matrix<Dual, 9, 1> yd;
  for (int k = 0; k < 9; ++k) yd[k] = Dual(y[k], 9, k);
  const Eigen::Matrix<Dual, 9, 1> f = rotation_rhs(yd, r, v, rho, settings, mu);
  Eigen::Matrix<double, 9, 9> j;
  for (int k = 0; k < 9; ++k) j.row(k) = f[k].derivatives().transpose();
  return j;
}

Vector9 rotation_part(const Vector18& x) {
  Vector9 y;
  y << x.segment<3>(6), x.segment<3>(9), x.segment<3>(12);
  return y;
}

}  // namespace

PassiveResiduals passive_residuals(const FullModel& model, const orbit::ForceModel& forces,
                                   const FullModelSettings& settings, const frames::State& orbit, const Params& p,
                                   double tau, int intervals, double step, bool aero_in_partials) {
  const double omega0 = settings.orbit_rate_rad_s;
  const auto initial = [&](const Params& q) {
    return model.initial_state(orbit, Angles{q[0], q[1], q[2]}, q.tail<3>(), Vector3d::Zero());
  };
  Vector18 x = initial(p);
  // Sensitivity of (omega, b1, b2) at t = 0: the rates enter directly; B(0) = C(0) A(angles) is
  // closed-form, differentiated centrally (its error, ~h^2, is far below the flow's).
  Sensitivity phi = Sensitivity::Zero();
  phi.block<3, 3>(0, 3) = Matrix3d::Identity();
  for (int k = 0; k < 3; ++k) {
    constexpr double h = 1e-6;
    Params plus = p, minus = p;
    plus[k] += h;
    minus[k] -= h;
    phi.col(k) = (rotation_part(initial(plus)) - rotation_part(initial(minus))) / (2 * h);
  }
  const double mu = forces.mu();
  const bool aero = settings.aerodynamic_torque;
  using Augmented = Eigen::Matrix<double, 18 + 54, 1>;
  const auto f = [&](double t, const Augmented& z) {
    const Vector18 xs = z.head<18>();
    const Eigen::Map<const Sensitivity> phi_t(z.data() + 18);
    const Vector3d r = xs.head<3>(), v = xs.segment<3>(3);
    const double rho = aero && aero_in_partials ? forces.density(t, forces.eci_to_ecef(t).transpose() * r) : 0.0;
    Augmented dz;
    dz.head<18>() = model.derivative(t, xs);
    Eigen::Map<Sensitivity>(dz.data() + 18) = rotation_jacobian(rotation_part(xs), r, v, rho, settings, mu) * phi_t;
    return dz;
  };
  Augmented z;
  z.head<18>() = x;
  Eigen::Map<Sensitivity>(z.data() + 18) = phi;

  PassiveResiduals out{Eigen::VectorXd(3 * (intervals + 1)), Eigen::MatrixXd(3 * (intervals + 1), 6)};
  double t = 0;
  for (int n = 0; n <= intervals; ++n) {
    const double target = n * tau;
    while (t < target) {
      const double h = std::min(step, target - t);
      z = integrate::rk4_step(f, t, z, h);
      t = (h == target - t) ? target : t + h;
      // Re-orthonormalising B moves it by the step's truncation error; the sensitivities are
      // left as integrated.
      Vector18 xs = z.head<18>();
      FullModel::orthonormalise(xs);
      z.head<18>() = xs;
    }
    const Vector18 xs = z.head<18>();
    const Eigen::Map<const Sensitivity> phi_n(z.data() + 18);
    // a_2i = sum_j c_j2 B_ji with the rows b1, b2, b3 = b1 x b2 of B (A = C^T B).
    const Matrix3d c = FullModel::orbital_to_greenwich(xs.head<3>(), xs.segment<3>(3));
    const Vector3d b1 = xs.segment<3>(9), b2 = xs.segment<3>(12);
    const Vector3d a2 = c(0, 1) * b1 + c(1, 1) * b2 + c(2, 1) * b1.cross(b2);
    out.residuals.segment<3>(3 * n) = xs.segment<3>(6) - omega0 * a2;
    Eigen::Matrix<double, 3, 9> d_residual;
    d_residual << Matrix3d::Identity(), -omega0 * (c(0, 1) * Matrix3d::Identity() - c(2, 1) * cross_matrix(b2)),
        -omega0 * (c(1, 1) * Matrix3d::Identity() + c(2, 1) * cross_matrix(b1));
    out.jacobian.middleRows<3>(3 * n) = d_residual * phi_n;
  }
  return out;
}

PassiveSearchResult search_passive_mode(const orbit::ForceModel& forces, const FullModelSettings& settings,
                                        const frames::State& orbit, const PassiveSearchSettings& s) {
  using Partials = PassiveSearchSettings::Partials;
  const FullModel model(forces, settings, ControlLaw::kPassive);
  FullModelSettings no_aero = settings;
  no_aero.aerodynamic_torque = false;
  const bool motion_without_aero = s.partials == Partials::kMotionWithoutAero;
  const FullModel partial_model(forces, motion_without_aero ? no_aero : settings, ControlLaw::kPassive);
  const double omega0 = settings.orbit_rate_rad_s;
  const double horizon = s.horizon_s > 0 ? s.horizon_s : 4 * constants::kPi / omega0;
  const double tau = horizon / s.intervals;
  Params p;
  p << 0, 0, 0, 0, omega0, 0;  // start at the equilibrium (7)
  Params scale;
  scale << 1e-5, 1e-5, 1e-5, 1e-5 * omega0, 1e-5 * omega0, 1e-5 * omega0;

  PassiveSearchResult result;
  const FullModelSettings& partial_settings = motion_without_aero ? no_aero : settings;
  const bool aero_in_partials = s.partials == Partials::kExact;
  // The residuals always come from the full model; the Jacobian from the variational equations
  // along `partial_model`'s motion (which, without aerodynamics, also gives its own residuals).
  Eigen::VectorXd r = passive_residuals(model, forces, settings, orbit, p, tau, s.intervals, s.step_s).residuals;
  result.phi_history.push_back(r.squaredNorm());
  for (int it = 0; it < s.max_iterations; ++it) {
    const Eigen::MatrixXd j =
        passive_residuals(partial_model, forces, partial_settings, orbit, p, tau, s.intervals, s.step_s, aero_in_partials).jacobian;
    // Column scaling keeps the normal equations well conditioned (angles vs rates).
    const Eigen::MatrixXd js = j * scale.asDiagonal();
    const Params step = scale.asDiagonal() * Params((js.transpose() * js).ldlt().solve(-js.transpose() * r));
    p += step;
    r = passive_residuals(model, forces, settings, orbit, p, tau, s.intervals, s.step_s).residuals;
    result.phi_history.push_back(r.squaredNorm());
    result.iterations = it + 1;
    if ((step.cwiseQuotient(scale)).cwiseAbs().maxCoeff() < 1e-3) {
      result.converged = true;
      break;
    }
  }
  result.angles = {p[0], p[1], p[2]};
  result.omega = p.tail<3>();
  return result;
}

}  // namespace orbitlab::attitude
