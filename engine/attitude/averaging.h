#pragma once
// S0 section 4, (13): the orthogonal matrix A0 closest in the mean to A(t) of a motion,
// Psi = sum_k tr((A(t_k) - A0)^T (A(t_k) - A0)), minimised over the angles (gamma, delta, beta)
// of A0 by Gauss-Newton as the paper does. The minimiser also has a closed form, the orthogonal
// polar factor of the mean of A(t_k) (Psi = const - 2 tr(A0^T sum A)); it is reported as a check.

#include <vector>

#include <Eigen/Core>

#include "engine/attitude/gyrostat.h"

namespace orbitlab::attitude {

struct AveragingResult {
  Angles angles;                      // of A0
  std::vector<double> psi_history;    // Psi per Gauss-Newton iteration, the start first
  int iterations = 0;
  bool converged = false;
  Angles polar_angles;                // the closed-form minimiser's angles
};

AveragingResult average_attitude(const std::vector<Eigen::Matrix3d>& samples, const Angles& start,
                                 int max_iterations = 20, double angle_tolerance_rad = 1e-12);

}  // namespace orbitlab::attitude
