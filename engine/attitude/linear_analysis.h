#pragma once
// Linear analysis of the simplified gyrostat model (S0 sections 5 and 6): numerical Jacobian of
// the full nonlinear right-hand side, the closed-form matrices Q1, Q2 of S0 (18) and (21), their
// eigenvalues and stability degree, and the triple-root gain synthesis of both sections.

#include <array>
#include <complex>
#include <functional>
#include <vector>

#include <Eigen/Core>

#include "engine/attitude/gyrostat.h"

namespace orbitlab::attitude {

using Matrix6 = Eigen::Matrix<double, 6, 6>;

// Central differences, step 1e-6 of each variable's scale (angles 1e-6 rad, rates 1e-6 omega_0,
// momenta 1e-3 N m s): truncation O(step^2), well below the Q entries.
Matrix9 numerical_jacobian(const std::function<Vector9(const Vector9&)>& f, const Vector9& x0,
                           const Vector9& steps);

// The two decoupled subsystems z1' = Q1 z1, z2' = Q2 z2 and which state entries they take.
struct Subsystems {
  Eigen::Matrix3d q1;
  Matrix6 q2;
};
// S0 (18), law (17) about (7): z1 = (omega2 - omega0, delta, h2), z2 = (omega1, omega3, gamma,
// beta, h1, h3).
inline constexpr std::array<int, 3> kLaw17Z1 = {1, 4, 7};
inline constexpr std::array<int, 6> kLaw17Z2 = {0, 2, 3, 5, 6, 8};
// S0 (21), law (19) about (20): z1 = (omega3 + omega0, delta + pi/2, h3), z2 = (omega1, omega2,
// gamma - pi/2, beta, h1, h2).
inline constexpr std::array<int, 3> kLaw19Z1 = {2, 4, 8};
inline constexpr std::array<int, 6> kLaw19Z2 = {0, 1, 3, 5, 6, 7};

Subsystems extract_subsystems(const Matrix9& jacobian, const std::array<int, 3>& z1,
                              const std::array<int, 6>& z2);
// Largest |entry| coupling the two subsystems (zero when the split of S0 holds).
double coupling(const Matrix9& jacobian, const std::array<int, 3>& z1, const std::array<int, 6>& z2);

// S0 (18) as printed.
Subsystems law17_closed_form(const GyrostatParameters& p, const ControlGains& k);
// S0 (21) with its two sign misprints in Q1 corrected: entry (1,1) is -k_omega3/I3 (printed
// +k_omega3/I3) and entry (2,1) is -1 (printed 1; near (20) delta' = -(omega3 + omega0)).
Subsystems law19_closed_form(const GyrostatParameters& p, const ControlGains& k);

std::vector<std::complex<double>> eigenvalues(const Eigen::MatrixXd& m);
// -max Re(lambda): S0's design criterion.
double stability_degree(const std::vector<std::complex<double>>& roots);
// det(lambda I - Q) = lambda^3 + c2 lambda^2 + c1 lambda + c0 -> (c2, c1, c0).
Eigen::Vector3d characteristic_polynomial(const Eigen::Matrix3d& q);

// Section 5: the z1 polynomial of law (17) has the triple root -alpha for
// k_h2 = alpha / 3, k_omega2 = (8/3) I2 alpha, alpha = omega0 sqrt((I3 - I1)/I2).
struct Law17PitchGains {
  double alpha, k_h2, k_omega2;
};
Law17PitchGains law17_triple_root_gains(const GyrostatParameters& p);

// Section 6: the z1 polynomial of law (19) has the triple root -alpha (any alpha > 0) for
// k_h3 = alpha^3 I3 / (3 omega0^2 (I1 - I2)), k_omega3 = I3 (3 alpha - k_h3),
// k_a3 = 3 (I3 alpha^2 - omega0^2 (I1 - I2)).
struct Law19YawGains {
  double k_h3, k_omega3, k_a3;
};
Law19YawGains law19_triple_root_gains(const GyrostatParameters& p, double alpha);

}  // namespace orbitlab::attitude
