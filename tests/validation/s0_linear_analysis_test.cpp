// Validation against Ignatov & Sazonov 2018 (seed 000), sections 2, 5 and 6: the attitude matrix,
// the equilibria, the linearised closed loops (18) and (21), the triple-root gains and the
// closed-loop roots, to the printed digits. Tolerances are half a unit of the last printed digit
// unless a comment says otherwise.
#include <cmath>
#include <complex>

#include <gtest/gtest.h>

#include <Eigen/Geometry>

#include "engine/attitude/gyrostat.h"
#include "engine/attitude/linear_analysis.h"
#include "engine/core/constants.h"
#include "engine/integrate/rk4.h"

namespace orbitlab::attitude {
namespace {

using Eigen::Vector3d;
using constants::kPi;

// S0 prints omega_0 = 1.125e-3 s^-1, rounded from the mean motion of the 425 km orbit.
GyrostatParameters printed_omega0() {
  GyrostatParameters p = seed000_gyrostat();
  p.orbit_rate_rad_s = 1.125e-3;
  return p;
}

Vector9 steps_for(const GyrostatParameters& p) {
  Vector9 s;
  s << Vector3d::Constant(1e-6 * p.orbit_rate_rad_s), Vector3d::Constant(1e-6), Vector3d::Constant(1e-3);
  return s;
}

Matrix9 jacobian(const GyrostatParameters& p, ControlLaw law, const ControlGains& k, const Vector9& x0) {
  const auto control = make_control_law(law, k);
  return numerical_jacobian([&](const Vector9& x) { return simplified_derivative(p, *control, x); }, x0, steps_for(p));
}

ControlGains section5_gains(const GyrostatParameters& p) {
  const Law17PitchGains pitch = law17_triple_root_gains(p);
  ControlGains k;
  k.k_h = Vector3d(3.00e-4, pitch.k_h2, 3.00e-4);  // k_h1 = k_h3 = 3.00e-4 s^-1 (section 5)
  k.k_omega = Vector3d(78.00, pitch.k_omega2, 26.16);
  return k;
}

ControlGains section6_gains(const GyrostatParameters& p) {
  const Law19YawGains yaw = law19_triple_root_gains(p, 5.30e-3);
  ControlGains k;
  k.k_h = Vector3d(-0.1, 0.05, yaw.k_h3);  // section 6
  k.k_omega = Vector3d(300, 300, yaw.k_omega3);
  k.k_a = Vector3d(0.055, 0.1, yaw.k_a3);
  return k;
}

void expect_root(const std::complex<double>& got, double re, double im, double re_tol, double im_tol) {
  EXPECT_NEAR(got.real(), re, re_tol) << got;
  EXPECT_NEAR(got.imag(), im, im_tol) << got;
}

// Section 2: A is the product of the three rotations (delta + pi/2 about X2, beta about the new
// X3, gamma about the new X1), which also checks the corrected a33.
TEST(S0Section2, AttitudeMatrixIsTheRotationProduct) {
  for (const Angles q : {Angles{0.3, -0.7, 0.2}, Angles{-1.2, 2.5, -0.4}, Angles{kPi / 2, -kPi / 2, 0}}) {
    const Eigen::Matrix3d product = (Eigen::AngleAxisd(q.delta + kPi / 2, Vector3d::UnitY()) *
                                     Eigen::AngleAxisd(q.beta, Vector3d::UnitZ()) *
                                     Eigen::AngleAxisd(q.gamma, Vector3d::UnitX()))
                                        .toRotationMatrix();
    EXPECT_LT((orbital_from_body(q) - product).norm(), 1e-15);
  }
  // (7): Ox1 along -OX3 and Ox2 along OX2; (20): Ox2 along OX3 and Ox3 along -OX2.
  const Eigen::Matrix3d a7 = orbital_from_body({0, 0, 0});
  EXPECT_DOUBLE_EQ(a7(2, 0), -1.0);
  EXPECT_DOUBLE_EQ(a7(1, 1), 1.0);
  const Eigen::Matrix3d a20 = orbital_from_body({kPi / 2, -kPi / 2, 0});
  EXPECT_NEAR(a20(2, 1), 1.0, 1e-15);
  EXPECT_NEAR(a20(1, 2), -1.0, 1e-15);
}

TEST(S0Section5, EquilibriumSevenIsARestPointOfLaw17) {
  const GyrostatParameters p = seed000_gyrostat();
  EXPECT_LT(simplified_derivative(p, *make_control_law(ControlLaw::kLaw17, section5_gains(p)), equilibrium_7(p)).norm(), 1e-18);
  EXPECT_LT(simplified_derivative(p, *make_control_law(ControlLaw::kPassive, {}), equilibrium_7(p)).norm(), 1e-18);
}

// alpha = 9.73e-4, k_h2 = 3.24e-4 s^-1 as printed. k_omega2: the printed formula (8/3) I2 alpha
// gives 28.80 N m s with the printed alpha (28.796 with the unrounded one); the printed 28.75 is a
// rounding slip of the paper, documented in spec/physics.md.
TEST(S0Section5, TripleRootGainsOfLaw17) {
  const Law17PitchGains g = law17_triple_root_gains(printed_omega0());
  EXPECT_NEAR(g.alpha, 9.73e-4, 0.005e-4);
  EXPECT_NEAR(g.k_h2, 3.24e-4, 0.005e-4);
  EXPECT_NEAR(g.k_omega2, 28.80, 0.005);
  EXPECT_NEAR(law17_triple_root_gains(seed000_gyrostat()).k_omega2, 28.80, 0.005);
  EXPECT_GT(std::abs(g.k_omega2 - 28.75), 0.04);  // the printed value is not the formula's
}

// The numerical Jacobian of the full nonlinear right-hand side about (7) splits into the two
// subsystems of (18) and equals the printed Q1, Q2 (relative 1e-6: the central-difference error).
TEST(S0Section5, NumericalJacobianEqualsThePrintedQ1Q2) {
  const GyrostatParameters p = seed000_gyrostat();
  const ControlGains k = section5_gains(p);
  const Matrix9 j = jacobian(p, ControlLaw::kLaw17, k, equilibrium_7(p));
  EXPECT_LT(coupling(j, kLaw17Z1, kLaw17Z2), 1e-12);
  const Subsystems numeric = extract_subsystems(j, kLaw17Z1, kLaw17Z2);
  const Subsystems printed = law17_closed_form(p, k);
  EXPECT_LT((numeric.q1 - printed.q1).norm(), 1e-6 * printed.q1.norm());
  EXPECT_LT((numeric.q2 - printed.q2).norm(), 1e-6 * printed.q2.norm());
  // The pitch polynomial is (lambda + alpha)^3.
  const double alpha = law17_triple_root_gains(p).alpha;
  const Eigen::Vector3d c = characteristic_polynomial(printed.q1);
  EXPECT_NEAR(c[0] / (3 * alpha), 1.0, 1e-12);
  EXPECT_NEAR(c[1] / (3 * alpha * alpha), 1.0, 1e-12);
  EXPECT_NEAR(c[2] / (alpha * alpha * alpha), 1.0, 1e-12);
}

// Section 5 roots of Q2 with k_h1 = k_h3 = 3.00e-4, k_omega1 = 78.00, k_omega3 = 26.16:
// -3.25e-4 +- 1.01e-3 i, -3.28e-4 +- 1.42e-3 i, -1.40e-3, -0.03.
TEST(S0Section5, ClosedLoopRootsOfLaw17) {
  const GyrostatParameters p = printed_omega0();
  const auto roots = eigenvalues(law17_closed_form(p, section5_gains(p)).q2);
  ASSERT_EQ(roots.size(), 6u);
  expect_root(roots[0], -3.25e-4, 1.01e-3, 0.005e-4, 0.005e-3);
  expect_root(roots[1], -3.25e-4, -1.01e-3, 0.005e-4, 0.005e-3);
  expect_root(roots[2], -3.28e-4, 1.42e-3, 0.005e-4, 0.005e-3);
  expect_root(roots[3], -3.28e-4, -1.42e-3, 0.005e-4, 0.005e-3);
  expect_root(roots[4], -1.40e-3, 0, 0.005e-3, 1e-12);
  expect_root(roots[5], -0.03, 0, 0.005, 1e-12);
  EXPECT_NEAR(stability_degree(roots), 3.25e-4, 0.005e-4);
}

TEST(S0Section6, EquilibriumTwentyIsARestPointOfLaw19) {
  const GyrostatParameters p = seed000_gyrostat();
  // cos(pi/2) is 6.1e-17 in double precision, hence 1e-15 rather than zero.
  EXPECT_LT(simplified_derivative(p, *make_control_law(ControlLaw::kLaw19, section6_gains(p)), equilibrium_20(p)).norm(), 1e-15);
  // Without control it is an (unstable) equilibrium of the passive motion too.
  EXPECT_LT(simplified_derivative(p, *make_control_law(ControlLaw::kPassive, {}), equilibrium_20(p)).norm(), 1e-15);
}

// alpha = 5.30e-3: k_h3 = -0.05, k_omega3 = 721.26, k_a3 = 0.95 as printed. k_omega3 is
// sensitive to omega_0 (dk/domega_0 = 2 I3 k_h3 / omega_0 ~ -1e6 s): the printed 1.125e-3 gives
// 721.38, the 425 km circular orbit (1.1251361e-3) 721.247, and 721.26 to the printed digits
// needs omega_0 = 1.12512e-3 (a = 6803.2 km: the paper's own, unprinted, value).
TEST(S0Section6, TripleRootGainsOfLaw19) {
  const Law19YawGains g = law19_triple_root_gains(seed000_gyrostat(), 5.30e-3);
  EXPECT_NEAR(g.k_h3, -0.05, 0.005);
  EXPECT_NEAR(g.k_a3, 0.95, 0.005);
  EXPECT_NEAR(g.k_omega3, 721.26, 0.02);
  GyrostatParameters paper = seed000_gyrostat();
  paper.orbit_rate_rad_s = 1.12512e-3;
  EXPECT_NEAR(law19_triple_root_gains(paper, 5.30e-3).k_omega3, 721.26, 0.005);
  EXPECT_NEAR(law19_triple_root_gains(printed_omega0(), 5.30e-3).k_omega3, 721.38, 0.005);
}

// About (20) the numerical Jacobian splits as (21). Q2 is as printed; Q1 equals the printed one
// except entries (1,1) and (2,1), whose printed signs are misprints: with them the pitch
// polynomial is unstable, with the corrected signs it is exactly (lambda + alpha)^3.
TEST(S0Section6, NumericalJacobianShowsTheTwoMisprintsOfQ1) {
  const GyrostatParameters p = seed000_gyrostat();
  const ControlGains k = section6_gains(p);
  const Matrix9 j = jacobian(p, ControlLaw::kLaw19, k, equilibrium_20(p));
  EXPECT_LT(coupling(j, kLaw19Z1, kLaw19Z2), 1e-9);
  const Subsystems numeric = extract_subsystems(j, kLaw19Z1, kLaw19Z2);
  const Subsystems corrected = law19_closed_form(p, k);
  EXPECT_LT((numeric.q1 - corrected.q1).norm(), 1e-6 * corrected.q1.norm());
  EXPECT_LT((numeric.q2 - corrected.q2).norm(), 1e-6 * corrected.q2.norm());

  Eigen::Matrix3d as_printed = corrected.q1;
  as_printed(0, 0) = -as_printed(0, 0);
  as_printed(1, 0) = -as_printed(1, 0);
  EXPECT_LT(stability_degree(eigenvalues(as_printed)), 0.0);  // a root in the right half-plane
  const Eigen::Vector3d c = characteristic_polynomial(corrected.q1);
  const double alpha = 5.30e-3;
  EXPECT_NEAR(c[0] / (3 * alpha), 1.0, 1e-12);
  EXPECT_NEAR(c[1] / (3 * alpha * alpha), 1.0, 1e-12);
  EXPECT_NEAR(c[2] / (alpha * alpha * alpha), 1.0, 1e-12);
}

// Section 6 roots of Q2: -2.01e-4 +- 1.13e-3 i, -8.85e-4, -2.21e-3, -0.012, -0.077.
TEST(S0Section6, ClosedLoopRootsOfLaw19) {
  const GyrostatParameters p = seed000_gyrostat();
  const auto roots = eigenvalues(law19_closed_form(p, section6_gains(p)).q2);
  ASSERT_EQ(roots.size(), 6u);
  expect_root(roots[0], -2.01e-4, 1.13e-3, 0.005e-4, 0.005e-3);
  expect_root(roots[1], -2.01e-4, -1.13e-3, 0.005e-4, 0.005e-3);
  expect_root(roots[2], -8.85e-4, 0, 0.005e-4, 1e-12);
  expect_root(roots[3], -2.21e-3, 0, 0.005e-3, 1e-12);
  expect_root(roots[4], -0.012, 0, 0.0005, 1e-12);
  expect_root(roots[5], -0.077, 0, 0.0005, 1e-12);
}

Vector9 simulate(const GyrostatParameters& p, ControlLaw law, const ControlGains& k, Vector9 x,
                 double duration_s) {
  const auto control = make_control_law(law, k);
  const auto f = [&](double, const Vector9& y) { return simplified_derivative(p, *control, y); };
  return integrate::rk4_advance(f, 0.0, x, duration_s, 1.0);
}

// The nonlinear simplified model under each law, from S0's initial rate errors of 0.01 deg/s on
// every axis ((14) for law (17); its section-6 analogue for law (19)): the motion settles on the
// equilibrium and the wheel momentum returns to zero, as the roots above promise (the slowest
// decays as exp(-3.25e-4 t) for (17), i.e. by e^-28 in a day; exp(-2.01e-4 t) for (19)).
TEST(S0Sections5And6, NonlinearClosedLoopsSettleWithoutMomentum) {
  const GyrostatParameters p = seed000_gyrostat();
  const double rate_error = 0.01 * constants::kDegToRad;
  Vector9 x7 = equilibrium_7(p);
  x7.head<3>() += Vector3d::Constant(rate_error);
  const Vector9 end7 = simulate(p, ControlLaw::kLaw17, section5_gains(p), x7, 86400);
  EXPECT_LT((end7 - equilibrium_7(p)).head<6>().norm(), 1e-9);
  EXPECT_LT(end7.tail<3>().norm(), 1e-6);  // N m s

  Vector9 x20 = equilibrium_20(p);
  x20.head<3>() += Vector3d::Constant(rate_error);
  const Vector9 end20 = simulate(p, ControlLaw::kLaw19, section6_gains(p), x20, 86400);
  EXPECT_LT((end20 - equilibrium_20(p)).head<6>().norm(), 1e-6);
  EXPECT_LT(end20.tail<3>().norm(), 1e-3);

  // Passive: the unstable equilibrium (20) is left, the stable (7) is kept (no damping though).
  const Vector9 passive20 = simulate(p, ControlLaw::kPassive, {}, x20, 86400);
  EXPECT_GT((passive20 - equilibrium_20(p)).head<6>().norm(), 0.1);
}

}  // namespace
}  // namespace orbitlab::attitude
