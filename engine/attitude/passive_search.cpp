#include "engine/attitude/passive_search.h"

#include <cmath>

#include <Eigen/Dense>

#include "engine/core/constants.h"
#include "engine/integrate/rk4.h"

namespace orbitlab::attitude {

namespace {

using Eigen::Vector3d;
using Params = Eigen::Matrix<double, 6, 1>;

Eigen::VectorXd residuals(const FullModel& model, const frames::State& orbit, const Params& p,
                          double omega0, double tau, int intervals, double step) {
  Vector18 x = model.initial_state(orbit, Angles{p[0], p[1], p[2]}, p.tail<3>(), Vector3d::Zero());
  const auto f = [&](double t, const Vector18& y) { return model.derivative(t, y); };
  Eigen::VectorXd r(3 * (intervals + 1));
  double t = 0;
  for (int n = 0; n <= intervals; ++n) {
    const double target = n * tau;
    while (t < target) {
      const double h = std::min(step, target - t);
      x = integrate::rk4_step(f, t, x, h);
      t = (h == target - t) ? target : t + h;
      FullModel::orthonormalise(x);
    }
    const Vector3d e2_body = FullModel::attitude_matrix(x).row(1).transpose();  // a_2i = sum_j c_j2 b_ji
    r.segment<3>(3 * n) = x.segment<3>(6) - omega0 * e2_body;
  }
  return r;
}

}  // namespace

PassiveSearchResult search_passive_mode(const orbit::ForceModel& forces, const FullModelSettings& settings,
                                        const frames::State& orbit, const PassiveSearchSettings& s) {
  const FullModel model(forces, settings, FullLaw::kPassive);
  FullModelSettings no_aero = settings;
  no_aero.aerodynamic_torque = false;
  const FullModel partial_model(forces, s.partials_without_aero ? no_aero : settings, FullLaw::kPassive);
  const double omega0 = settings.orbit_rate_rad_s;
  const double horizon = s.horizon_s > 0 ? s.horizon_s : 4 * constants::kPi / omega0;
  const double tau = horizon / s.intervals;
  Params p;
  p << 0, 0, 0, 0, omega0, 0;  // start at the equilibrium (7)
  Params scale;
  scale << 1e-5, 1e-5, 1e-5, 1e-5 * omega0, 1e-5 * omega0, 1e-5 * omega0;

  PassiveSearchResult result;
  Eigen::VectorXd r = residuals(model, orbit, p, omega0, tau, s.intervals, s.step_s);
  result.phi_history.push_back(r.squaredNorm());
  for (int it = 0; it < s.max_iterations; ++it) {
    Eigen::MatrixXd j(r.size(), 6);
    for (int k = 0; k < 6; ++k) {
      Params plus = p, minus = p;
      plus[k] += scale[k];
      minus[k] -= scale[k];
      j.col(k) = (residuals(partial_model, orbit, plus, omega0, tau, s.intervals, s.step_s) -
                  residuals(partial_model, orbit, minus, omega0, tau, s.intervals, s.step_s)) /
                 (2 * scale[k]);
    }
    // Column scaling keeps the normal equations well conditioned (angles vs rates).
    const Eigen::MatrixXd js = j * scale.asDiagonal();
    const Params step = scale.asDiagonal() * Params((js.transpose() * js).ldlt().solve(-js.transpose() * r));
    p += step;
    r = residuals(model, orbit, p, omega0, tau, s.intervals, s.step_s);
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
