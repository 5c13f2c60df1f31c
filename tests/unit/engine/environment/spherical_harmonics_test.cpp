#include "engine/environment/spherical_harmonics.h"

#include <cmath>

#include <gtest/gtest.h>

#include <Eigen/Geometry>

#include "engine/core/constants.h"

namespace orbitlab::environment {
namespace {

using Eigen::Vector3d;

const Vector3d kCheckPoint(6.0e6, 2.0e6, 2.5e6);  // shared/data README section 1

struct CheckValue {
  int degree;
  double potential, ax, ay, az;
};

// shared/data README, section 1: EGM96 potential and acceleration at (6000, 2000, 2500) km
// Earth-fixed, all terms n <= N including C00, computed with an independent analytic gradient.
// Printed to 4 decimals (U) and 9 decimals (a): those are the tolerances.
class Egm96CheckValues : public ::testing::TestWithParam<CheckValue> {};

TEST_P(Egm96CheckValues, MatchThePublishedDigits) {
  const CheckValue v = GetParam();
  const SphericalHarmonicGravity g(egm96_coefficients(v.degree), v.degree, v.degree);
  EXPECT_NEAR(g.potential(kCheckPoint), v.potential, 1e-4);
  const Vector3d a = g.acceleration(kCheckPoint);
  EXPECT_NEAR(a.x(), v.ax, 1e-9);
  EXPECT_NEAR(a.y(), v.ay, 1e-9);
  EXPECT_NEAR(a.z(), v.az, 1e-9);
}

INSTANTIATE_TEST_SUITE_P(
    Degrees, Egm96CheckValues,
    ::testing::Values(CheckValue{2, 58628063.6478, -7.607171405, -2.535798146, -3.178726814},
                      CheckValue{8, 58628153.6150, -7.607255900, -2.535810789, -3.178693847},
                      CheckValue{20, 58628130.4260, -7.607228428, -2.535816919, -3.178702227},
                      CheckValue{70, 58628130.2917, -7.607238900, -2.535825805, -3.178692522}));

TEST(SphericalHarmonics, CoefficientsMatchTheFileCheckValues) {
  const GravityCoefficients c = egm96_coefficients(7);
  EXPECT_DOUBLE_EQ(c.cbar(2, 0), -4.84165371736e-4);
  EXPECT_DOUBLE_EQ(c.cbar(2, 2), 2.43914352398e-6);
  EXPECT_DOUBLE_EQ(c.sbar(2, 2), -1.40016683654e-6);
  EXPECT_DOUBLE_EQ(c.cbar(5, 3), -4.51955406071e-7);
  EXPECT_DOUBLE_EQ(c.sbar(7, 1), 9.54336911867e-8);
  EXPECT_THROW(egm96_coefficients(71), std::invalid_argument);
  EXPECT_THROW(parse_gravity_coefficients("n,m,C,S\n2,0,1.0,0\n", 1, 1, 2), std::invalid_argument);
  EXPECT_THROW(parse_gravity_coefficients("2,0,abc,0\n", 1, 1, 2), std::invalid_argument);
}

// Degree 2 order 0 is the J2 field with J2 = -sqrt(5) Cbar20 (taken from the same file, so the
// comparison is purely numerical: agreement to a few ulp of the J2 term).
TEST(SphericalHarmonics, ZonalDegreeTwoEqualsTheJ2Model) {
  const GravityCoefficients c = egm96_coefficients(2);
  const SphericalHarmonicGravity sh(c, 2, 0);
  const auto j2 = make_gravity({GravityKind::kJ2, c.mu_m3_s2, c.reference_radius_m,
                                -std::sqrt(5.0) * c.cbar(2, 0)});
  for (const Vector3d& r : {kCheckPoint, Vector3d(-3e6, 5e6, -4e6), Vector3d(1e3, -2e3, 7e6)}) {
    EXPECT_LT((sh.acceleration(r) - j2->acceleration(r)).norm(), 1e-14 * j2->acceleration(r).norm());
    EXPECT_NEAR(sh.potential(r) / j2->potential(r), 1.0, 1e-15);
  }
}

// Central difference of U with 1 m steps: truncation ~1e-12, round-off ~U eps / h ~ 1e-8 m/s^2.
TEST(SphericalHarmonics, AccelerationIsTheGradientOfThePotential) {
  const SphericalHarmonicGravity g(egm96_coefficients(16), 16, 16);
  // The last point is on the axis, where every Vbar_mm and Wbar_mm of m > 0 vanishes.
  for (const Vector3d& r : {kCheckPoint, Vector3d(-1.2e6, 6.5e6, -2.9e6), Vector3d(3e5, 2e5, -6.8e6), Vector3d(0, 0, 6.9e6)}) {
    Vector3d numeric;
    for (int k = 0; k < 3; ++k) {
      Vector3d dr = Vector3d::Zero();
      dr[k] = 1.0;
      numeric[k] = (g.potential(r + dr) - g.potential(r - dr)) / 2.0;
    }
    EXPECT_LT((g.acceleration(r) - numeric).norm(), 5e-8);
  }
}

// Turning the field by alpha about z (Cbar' + i Sbar' = (Cbar + i Sbar) e^{i m alpha}) and the
// point with it must turn the acceleration with it: checks every sectorial/tesseral term's signs.
TEST(SphericalHarmonics, RotatingFieldAndPointAboutZRotatesTheAcceleration) {
  const double alpha = 0.83;
  GravityCoefficients base = egm96_coefficients(16);
  GravityCoefficients turned = base;
  for (int n = 0; n <= 16; ++n) {
    for (int m = 0; m <= n; ++m) {
      const int k = n * (n + 1) / 2 + m;
      turned.c[k] = base.c[k] * std::cos(m * alpha) - base.s[k] * std::sin(m * alpha);
      turned.s[k] = base.c[k] * std::sin(m * alpha) + base.s[k] * std::cos(m * alpha);
    }
  }
  const SphericalHarmonicGravity g(base, 16, 16), g_turned(turned, 16, 16);
  const Eigen::Matrix3d rot = Eigen::AngleAxisd(alpha, Vector3d::UnitZ()).toRotationMatrix();
  EXPECT_LT((g_turned.acceleration(rot * kCheckPoint) - rot * g.acceleration(kCheckPoint)).norm(), 1e-12);
  EXPECT_NEAR(g_turned.potential(rot * kCheckPoint), g.potential(kCheckPoint), 1e-6);
}

// The gradient is symmetric, trace-free (Laplace: the field is harmonic outside the Earth) and
// matches a central difference of the acceleration (h = 1 m, error ~1e-13 s^-2).
TEST(SphericalHarmonics, AccelerationGradientIsExactSymmetricAndTraceFree) {
  const SphericalHarmonicGravity g(egm96_coefficients(16), 16, 16);
  const Vector3d r(-1.2e6, 6.5e6, -2.9e6);
  const Eigen::Matrix3d grad = g.acceleration_gradient(r);
  Eigen::Matrix3d numeric;
  for (int k = 0; k < 3; ++k) {
    Vector3d dr = Vector3d::Zero();
    dr[k] = 1.0;
    numeric.col(k) = (g.acceleration(r + dr) - g.acceleration(r - dr)) / 2.0;
  }
  EXPECT_LT((grad - numeric).norm(), 1e-11);
  EXPECT_LT((grad - grad.transpose()).norm(), 1e-18);
  EXPECT_LT(std::abs(grad.trace()), 1e-18);
  EXPECT_GT(grad.norm(), 1e-6);  // ~2 mu/r^3: the check is not vacuous
}

TEST(SphericalHarmonics, RejectsDegreesOutsideTheCoefficients) {
  EXPECT_THROW(SphericalHarmonicGravity(egm96_coefficients(8), 9, 9), std::invalid_argument);
  EXPECT_THROW(SphericalHarmonicGravity(egm96_coefficients(8), 8, 9), std::invalid_argument);
}

}  // namespace
}  // namespace orbitlab::environment
