#include "engine/attitude/control_law.h"

#include <Eigen/Geometry>
#include <gtest/gtest.h>

#include "engine/attitude/gyrostat.h"

namespace orbitlab::attitude {
namespace {

using Eigen::Matrix3d;
using Eigen::Vector3d;

const Vector3d kInertia(2600, 11100, 10900);
constexpr double kW0 = 1.125e-3;

ControlGains gains() {
  ControlGains k;
  k.k_omega = Vector3d(10, 20, 30);
  k.k_h = Vector3d(1e-3, 2e-3, 3e-3);
  k.k_a = Vector3d(0.1, 0.2, 0.3);
  k.xi = 2e-3;
  return k;
}

// At its design equilibrium — (7) for laws 11 (A0 there), 15 and 17, (20) for law 19 — with
// H = 0, no law pushes.
TEST(ControlLaw, EveryLawIsQuietAtItsEquilibrium) {
  const GyrostatParameters p{kInertia, kW0};
  const auto quiet_at = [&](ControlLaw law, const Vector9& x) {
    const Matrix3d a = orbital_from_body({x[3], x[4], x[5]});
    const Vector3d omega = x.head<3>(), h = x.tail<3>();
    return make_control_law(law, gains(), a)->torque({a, omega, h, kInertia, kW0}).norm();
  };
  for (ControlLaw law : {ControlLaw::kPassive, ControlLaw::kLaw11, ControlLaw::kLaw15, ControlLaw::kLaw17}) {
    EXPECT_LT(quiet_at(law, equilibrium_7(p)), 1e-15) << static_cast<int>(law);
  }
  EXPECT_LT(quiet_at(ControlLaw::kLaw19, equilibrium_20(p)), 1e-15);
  EXPECT_GT(quiet_at(ControlLaw::kLaw19, equilibrium_7(p)), 0.01);  // (7) is not law 19's
  EXPECT_FALSE(make_control_law(ControlLaw::kPassive, gains())->drives_wheels());
  EXPECT_TRUE(make_control_law(ControlLaw::kLaw17, gains())->drives_wheels());
}

// S0 (17): K_h H - K_omega (omega - omega_0 e2), whatever the attitude.
TEST(ControlLaw, Law17ReadsRatesAndMomentumOnly) {
  const auto law = make_control_law(ControlLaw::kLaw17, gains());
  const Vector3d omega(1e-4, kW0 + 2e-4, -3e-4), h(1, 2, 3);
  const Matrix3d tilted = orbital_from_body({0.1, 0.2, 0.3});
  const Vector3d expected = gains().k_h.cwiseProduct(h) - gains().k_omega.cwiseProduct(omega - kW0 * Vector3d::UnitY());
  EXPECT_EQ(law->torque({tilted, omega, h, kInertia, kW0}), expected);
  EXPECT_EQ(law->torque({Matrix3d::Identity(), omega, h, kInertia, kW0}), expected);
}

// Law (11) holds A0: at A = A0 with the orbital rate it is quiet; a small turn about x1 away
// from A0 is pushed back (the torque's x1 component opposes the offset).
TEST(ControlLaw, Law11PullsTowardItsTarget) {
  const Matrix3d a0 = orbital_from_body({0.2, -0.1, 0.05});
  const auto law = make_control_law(ControlLaw::kLaw11, gains(), a0);
  const Vector3d h = Vector3d::Zero();
  const Vector3d omega0 = kW0 * a0.row(1).transpose();
  EXPECT_LT(law->torque({a0, omega0, h, kInertia, kW0}).norm(), 1e-15);
  const Matrix3d turned = a0 * Eigen::AngleAxisd(1e-3, Vector3d::UnitX()).toRotationMatrix();
  const Vector3d m = law->torque({turned, kW0 * turned.row(1).transpose(), h, kInertia, kW0});
  EXPECT_LT(m.x(), 0);
  EXPECT_NEAR(m.x(), -gains().xi * gains().xi * kInertia.x() * 1e-3, 1e-9);
}

// The simplified model's derivative uses the law it is given: the passive gyrostat keeps H.
TEST(ControlLaw, SimplifiedModelFollowsTheLaw) {
  const GyrostatParameters p{kInertia, kW0};
  Vector9 x = equilibrium_7(p);
  x.tail<3>() = Vector3d(1, 0, 0);
  EXPECT_EQ(simplified_derivative(p, *make_control_law(ControlLaw::kPassive, gains()), x).tail<3>(), Vector3d::Zero());
  EXPECT_NE(simplified_derivative(p, *make_control_law(ControlLaw::kLaw17, gains()), x).tail<3>(), Vector3d::Zero());
}

}  // namespace
}  // namespace orbitlab::attitude
