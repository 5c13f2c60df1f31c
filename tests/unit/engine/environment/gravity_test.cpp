#include "engine/environment/gravity.h"

#include <cmath>

#include <gtest/gtest.h>

#include <Eigen/Geometry>

#include "engine/core/constants.h"

namespace orbitlab::environment {
namespace {

using Eigen::Vector3d;

// Central difference of the potential; step 1 m gives truncation ~1e-12 m/s^2 and round-off
// ~U*eps/h ~ 1e-8 m/s^2, hence the 1e-7 tolerance.
Vector3d numeric_gradient(const GravityModel& g, const Vector3d& r) {
  Vector3d grad;
  for (int k = 0; k < 3; ++k) {
    Vector3d dr = Vector3d::Zero();
    dr[k] = 1.0;
    grad[k] = (g.potential(r + dr) - g.potential(r - dr)) / 2.0;
  }
  return grad;
}

TEST(Gravity, AccelerationIsTheGradientOfThePotential) {
  for (GravityKind kind : {GravityKind::kPointMass, GravityKind::kJ2}) {
    const auto g = make_gravity(earth_gravity_settings(kind));
    for (const Vector3d& r : {Vector3d(6.0e6, 2.0e6, 2.5e6), Vector3d(-1e6, 6.5e6, -3e6),
                              Vector3d(0, 0, 7e6)}) {
      EXPECT_LT((g->acceleration(r) - numeric_gradient(*g, r)).norm(), 1e-7);
    }
  }
}

// Check value of shared/data README, section 1: EGM96 truncated at degree 2 at
// r = (6000, 2000, 2500) km. That field is this J2 model plus the sectorial C22/S22 term and the
// tesseral C21/S21 (~1e-9, worth ~2e-8 m/s^2 here, left out). The test adds C22/S22 in closed form:
// U22 = 3 mu R^2 / r^5 (C22 (x^2 - y^2) + 2 S22 x y), unnormalised C22 = sqrt(5/12) Cbar22.
// The tolerance 5e-8 m/s^2 covers the omitted C21/S21 term.
TEST(Gravity, J2PlusSectorialTermMatchesEgm96DegreeTwoReference) {
  const auto g = make_gravity(earth_gravity_settings(GravityKind::kJ2));
  const Vector3d r(6.0e6, 2.0e6, 2.5e6);
  const double c22 = std::sqrt(5.0 / 12.0) * 2.43914352398e-6;
  const double s22 = std::sqrt(5.0 / 12.0) * -1.40016683654e-6;
  const double k = 3 * constants::kEarthMu_m3_s2 * std::pow(constants::kEarthGravityRadius_m, 2);
  const double rn = r.norm();
  const double q = c22 * (r.x() * r.x() - r.y() * r.y()) + 2 * s22 * r.x() * r.y();
  const Vector3d dq(2 * c22 * r.x() + 2 * s22 * r.y(), -2 * c22 * r.y() + 2 * s22 * r.x(), 0);
  const Vector3d a22 = k * (dq / std::pow(rn, 5) - 5 * q * r / std::pow(rn, 7));
  const Vector3d a = g->acceleration(r) + a22;
  EXPECT_NEAR(a.x(), -7.607171405, 5e-8);
  EXPECT_NEAR(a.y(), -2.535798146, 5e-8);
  EXPECT_NEAR(a.z(), -3.178726814, 5e-8);
  // Without the sectorial term the model is off by ~8e-5 m/s^2: the check above is sharp.
  EXPECT_GT((g->acceleration(r) - a).norm(), 5e-5);
}

// A zonal field is symmetric about the z axis: rotating the point about z rotates the
// acceleration with it.
TEST(Gravity, J2IsAxiallySymmetric) {
  const auto g = make_gravity(earth_gravity_settings(GravityKind::kJ2));
  const Vector3d r(6.0e6, 2.0e6, 2.5e6);
  const Eigen::Matrix3d rot = Eigen::AngleAxisd(0.7, Vector3d::UnitZ()).toRotationMatrix();
  EXPECT_LT((g->acceleration(rot * r) - rot * g->acceleration(r)).norm(), 1e-12);
  EXPECT_NEAR(g->potential(rot * r), g->potential(r), 1e-6);
}

}  // namespace
}  // namespace orbitlab::environment
