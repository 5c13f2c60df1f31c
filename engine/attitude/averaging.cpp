#include "engine/attitude/averaging.h"

#include <cmath>

#include <Eigen/Dense>

#include "engine/attitude/full_model.h"

namespace orbitlab::attitude {

namespace {

using Eigen::Matrix3d;
using Eigen::Vector3d;

double psi(const std::vector<Matrix3d>& samples, const Matrix3d& a0) {
  double sum = 0;
  for (const Matrix3d& a : samples) sum += (a - a0).squaredNorm();  // tr(D^T D) = |D|_F^2
  return sum;
}

Matrix3d a0_of(const Vector3d& q) { return orbital_from_body({q[0], q[1], q[2]}); }

}  // namespace

AveragingResult average_attitude(const std::vector<Matrix3d>& samples, const Angles& start,
                                 int max_iterations, double tolerance) {
  AveragingResult result;
  Vector3d q(start.gamma, start.delta, start.beta);
  // Residuals r = vec(A(t_k) - A0(q)); Jacobian dr/dq = -vec(dA0/dq) for every sample, so the
  // normal equations reduce to N J0^T J0 dq = J0^T sum_k vec(A_k - A0), J0 = dvec(A0)/dq.
  Matrix3d sum = Matrix3d::Zero();
  for (const Matrix3d& a : samples) sum += a;
  const double n = static_cast<double>(samples.size());
  result.psi_history.push_back(psi(samples, a0_of(q)));
  for (int it = 0; it < max_iterations; ++it) {
    Eigen::Matrix<double, 9, 3> j0;
    for (int k = 0; k < 3; ++k) {
      Vector3d dq = Vector3d::Zero();
      dq[k] = 1e-7;
      const Matrix3d d = (a0_of(q + dq) - a0_of(q - dq)) / 2e-7;
      j0.col(k) = Eigen::Map<const Eigen::Matrix<double, 9, 1>>(d.data());
    }
    const Matrix3d mean_residual = sum / n - a0_of(q);
    const Eigen::Matrix<double, 9, 1> r = Eigen::Map<const Eigen::Matrix<double, 9, 1>>(mean_residual.data());
    const Vector3d step = (j0.transpose() * j0).ldlt().solve(j0.transpose() * r);
    q += step;
    result.psi_history.push_back(psi(samples, a0_of(q)));
    result.iterations = it + 1;
    if (step.cwiseAbs().maxCoeff() < tolerance) {
      result.converged = true;
      break;
    }
  }
  result.angles = {q[0], q[1], q[2]};
  // Closed form: A0 = U V^T from the SVD of the mean (det +1 here: A(t) stays near a rotation).
  Eigen::JacobiSVD<Matrix3d> svd(sum / n, Eigen::ComputeFullU | Eigen::ComputeFullV);
  const Matrix3d polar = svd.matrixU() * svd.matrixV().transpose();
  result.polar_angles = FullModel::angles_from(polar);
  return result;
}

}  // namespace orbitlab::attitude
