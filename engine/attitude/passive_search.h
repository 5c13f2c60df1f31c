#pragma once
// S0 section 3: initial conditions of the passive gravity-gradient mode (h = 0) that keep the
// full-model motion closest to rest in the orbital frame, by Gauss-Newton on
// Phi' = sum_{n=0..N} sum_i [omega_i(n tau) - omega_0 a_2i(n tau)]^2, tau = T/N (S0 (8); the
// paper takes T = 4 pi / omega_0, N = 80). Unknowns: gamma, delta, beta, omega_1..3 at t = 0.
// Partial derivatives: as S0, from the variational equations of the rotational motion, integrated
// with it (the orbit does not depend on the attitude: the drag's ballistic coefficient is fixed),
// their Jacobian by automatic differentiation; S0 drops the aerodynamic terms from them.

#include <vector>

#include <Eigen/Core>

#include "engine/attitude/full_model.h"

namespace orbitlab::attitude {

struct PassiveSearchSettings {
  double horizon_s = 0;   // T; 0 = 4 pi / omega_0
  int intervals = 80;     // N
  double step_s = 2.0;    // RK4 step of the flow
  int max_iterations = 15;
  // Where the partials of the residuals come from (the residuals always from the full model).
  // S0: "the variational equations, in which the terms of the aerodynamic torque were dropped",
  // which reads two ways; the exact partials are the third choice (issue 20).
  enum class Partials {
    kMotionWithoutAero,        // the variational equations of the motion without the aerodynamic torque
    kFullMotionWithoutAeroTerms,  // along the full motion, its aerodynamic terms dropped from them
    kExact,                    // along the full motion, aerodynamic terms kept: Gauss-Newton on Phi' itself
  };
  Partials partials = Partials::kMotionWithoutAero;
};

// The residuals of S0 (8) at p = (gamma, delta, beta, omega_1..3) and, from the variational
// equations, their Jacobian with respect to p; exposed for tests.
struct PassiveResiduals {
  Eigen::VectorXd residuals;      // 3 (N + 1): omega(n tau) - omega_0 a_2(n tau)
  Eigen::MatrixXd jacobian;       // 3 (N + 1) x 6
};
// Along the motion of `model`; the variational equations keep the aerodynamic terms when
// `settings.aerodynamic_torque` and `aero_in_partials` both hold.
PassiveResiduals passive_residuals(const FullModel& model, const orbit::ForceModel& forces,
                                   const FullModelSettings& settings, const frames::State& orbit_eci,
                                   const Eigen::Matrix<double, 6, 1>& p, double tau, int intervals, double step_s,
                                   bool aero_in_partials = true);

struct PassiveSearchResult {
  Angles angles;
  Eigen::Vector3d omega;
  std::vector<double> phi_history;  // Phi' per iteration, the start first
  int iterations = 0;
  bool converged = false;
};

PassiveSearchResult search_passive_mode(const orbit::ForceModel& forces, const FullModelSettings& model,
                                        const frames::State& orbit_eci, const PassiveSearchSettings& s);

}  // namespace orbitlab::attitude
