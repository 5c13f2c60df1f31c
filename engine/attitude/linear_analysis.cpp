#include "engine/attitude/linear_analysis.h"

#include <algorithm>
#include <cmath>

#include <Eigen/Eigenvalues>
#include <Eigen/LU>

namespace orbitlab::attitude {

Matrix9 numerical_jacobian(const std::function<Vector9(const Vector9&)>& f, const Vector9& x0,
                           const Vector9& steps) {
  Matrix9 j;
  for (int k = 0; k < 9; ++k) {
    Vector9 plus = x0, minus = x0;
    plus[k] += steps[k];
    minus[k] -= steps[k];
    j.col(k) = (f(plus) - f(minus)) / (2 * steps[k]);
  }
  return j;
}

Subsystems extract_subsystems(const Matrix9& j, const std::array<int, 3>& z1,
                              const std::array<int, 6>& z2) {
  Subsystems s;
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c) s.q1(r, c) = j(z1[r], z1[c]);
  for (int r = 0; r < 6; ++r)
    for (int c = 0; c < 6; ++c) s.q2(r, c) = j(z2[r], z2[c]);
  return s;
}

double coupling(const Matrix9& j, const std::array<int, 3>& z1, const std::array<int, 6>& z2) {
  double worst = 0;
  for (int a : z1) {
    for (int b : z2) worst = std::max({worst, std::abs(j(a, b)), std::abs(j(b, a))});
  }
  return worst;
}

Subsystems law17_closed_form(const GyrostatParameters& p, const ControlGains& k) {
  const double I1 = p.inertia_kg_m2[0], I2 = p.inertia_kg_m2[1], I3 = p.inertia_kg_m2[2];
  const double w0 = p.orbit_rate_rad_s;
  Subsystems s;
  s.q1 << -k.k_omega[1] / I2, 3 * w0 * w0 * (I1 - I3) / I2, k.k_h[1] / I2,  //
      1, 0, 0,                                                              //
      k.k_omega[1], 0, -k.k_h[1];
  s.q2 << -k.k_omega[0] / I1, w0 * (I2 - I3) / I1, 0, 0, k.k_h[0] / I1, 0,                     //
      w0 * (I1 - I2) / I3, -k.k_omega[2] / I3, 0, 3 * w0 * w0 * (I1 - I2) / I3, 0, k.k_h[2] / I3,  //
      1, 0, 0, -w0, 0, 0,                                                                     //
      0, 1, w0, 0, 0, 0,                                                                      //
      k.k_omega[0], 0, 0, 0, -k.k_h[0], -w0,                                                  //
      0, k.k_omega[2], 0, 0, w0, -k.k_h[2];
  return s;
}

Subsystems law19_closed_form(const GyrostatParameters& p, const ControlGains& k) {
  const double I1 = p.inertia_kg_m2[0], I2 = p.inertia_kg_m2[1], I3 = p.inertia_kg_m2[2];
  const double w0 = p.orbit_rate_rad_s;
  Subsystems s;
  s.q1 << -k.k_omega[2] / I3, (3 * w0 * w0 * (I1 - I2) + k.k_a[2]) / I3, k.k_h[2] / I3,  //
      -1, 0, 0,                                                                        //
      k.k_omega[2], -k.k_a[2], -k.k_h[2];
  s.q2 << -k.k_omega[0] / I1, w0 * (I3 - I2) / I1, (3 * w0 * w0 * (I2 - I3) - 2 * k.k_a[0]) / I1,
      k.k_omega[0] * w0 / I1, k.k_h[0] / I1, 0,  //
      w0 * (I1 - I3) / I2, -k.k_omega[1] / I2, -k.k_omega[1] * w0 / I2, -k.k_a[1] / I2, 0,
      k.k_h[1] / I2,                                                       //
      1, 0, 0, -w0, 0, 0,                                                  //
      0, 1, w0, 0, 0, 0,                                                   //
      k.k_omega[0], 0, 2 * k.k_a[0], -k.k_omega[0] * w0, -k.k_h[0], -w0,  //
      0, k.k_omega[1], k.k_omega[1] * w0, k.k_a[1], w0, -k.k_h[1];
  return s;
}

std::vector<std::complex<double>> eigenvalues(const Eigen::MatrixXd& m) {
  Eigen::EigenSolver<Eigen::MatrixXd> solver(m, false);
  std::vector<std::complex<double>> roots(solver.eigenvalues().data(),
                                          solver.eigenvalues().data() + m.rows());
  // Rightmost first; a conjugate pair with the positive imaginary part first.
  std::sort(roots.begin(), roots.end(), [](const auto& a, const auto& b) {
    if (a.real() != b.real()) return a.real() > b.real();
    return a.imag() > b.imag();
  });
  return roots;
}

double stability_degree(const std::vector<std::complex<double>>& roots) {
  double rightmost = -INFINITY;
  for (const auto& r : roots) rightmost = std::max(rightmost, r.real());
  return -rightmost;
}

Eigen::Vector3d characteristic_polynomial(const Eigen::Matrix3d& q) {
  const double minors = q(0, 0) * q(1, 1) - q(0, 1) * q(1, 0) + q(0, 0) * q(2, 2) -
                        q(0, 2) * q(2, 0) + q(1, 1) * q(2, 2) - q(1, 2) * q(2, 1);
  return {-q.trace(), minors, -q.determinant()};
}

Law17PitchGains law17_triple_root_gains(const GyrostatParameters& p) {
  const double I1 = p.inertia_kg_m2[0], I2 = p.inertia_kg_m2[1], I3 = p.inertia_kg_m2[2];
  const double alpha = p.orbit_rate_rad_s * std::sqrt((I3 - I1) / I2);
  return {alpha, alpha / 3, 8.0 / 3.0 * I2 * alpha};
}

Law19YawGains law19_triple_root_gains(const GyrostatParameters& p, double alpha) {
  const double I1 = p.inertia_kg_m2[0], I2 = p.inertia_kg_m2[1], I3 = p.inertia_kg_m2[2];
  const double w0 = p.orbit_rate_rad_s;
  const double k_h3 = alpha * alpha * alpha * I3 / (3 * w0 * w0 * (I1 - I2));
  return {k_h3, I3 * (3 * alpha - k_h3), 3 * (I3 * alpha * alpha - w0 * w0 * (I1 - I2))};
}

}  // namespace orbitlab::attitude
