#include "engine/attitude/passive_search.h"

#include <gtest/gtest.h>

#include "engine/core/constants.h"
#include "tests/support/seed000_orbit.h"

namespace orbitlab::attitude {
namespace {

using Params = Eigen::Matrix<double, 6, 1>;

// A 400 x 450 km orbit under J2 with exponential drag: enough for every term of the rotation's
// variational equations (gravity gradient, aerodynamics, the Earth's rotation) to matter.
orbit::ForceModelSettings forces_settings() {
  orbit::ForceModelSettings s;
  orbit::DragSettings drag;
  drag.atmosphere.kind = environment::AtmosphereKind::kExponential;
  drag.cd_area_over_mass_m2_kg = 1.81e-3;
  s.drag = drag;
  return s;
}

// The variational equations give the same Jacobian as central differences of the residuals,
// with and without the aerodynamic torque, away from the equilibrium (several degrees off) so
// that the nonlinear terms count. Tolerance 1e-5 of the largest entry: the differences' own
// truncation and round-off at the chosen steps.
class PassiveJacobian : public ::testing::TestWithParam<bool> {};

TEST_P(PassiveJacobian, VariationalEquationsMatchCentralDifferences) {
  const orbit::ForceModel forces(forces_settings());
  FullModelSettings settings;
  settings.orbit_rate_rad_s = 1.1251361e-3;
  settings.aerodynamic_torque = GetParam();
  const FullModel model(forces, settings, ControlLaw::kPassive);
  const frames::State orbit = testing::seed000_orbit(forces.mu());
  const double w0 = settings.orbit_rate_rad_s;
  Params p;
  p << 0.05, 0.08, -0.04, 2e-4, w0 * 1.1, -1e-4;
  constexpr double tau = 300;
  constexpr int intervals = 8;
  const PassiveResiduals at = passive_residuals(model, forces, settings, orbit, p, tau, intervals, 2.0);
  ASSERT_EQ(at.jacobian.rows(), 27);
  Params scale;
  scale << 1e-6, 1e-6, 1e-6, 1e-6 * w0, 1e-6 * w0, 1e-6 * w0;
  Eigen::MatrixXd differences(at.jacobian.rows(), 6);
  for (int k = 0; k < 6; ++k) {
    Params plus = p, minus = p;
    plus[k] += scale[k];
    minus[k] -= scale[k];
    differences.col(k) = (passive_residuals(model, forces, settings, orbit, plus, tau, intervals, 2.0).residuals -
                          passive_residuals(model, forces, settings, orbit, minus, tau, intervals, 2.0).residuals) /
                         (2 * scale[k]);
  }
  for (int k = 0; k < 6; ++k) {
    const double size = differences.col(k).cwiseAbs().maxCoeff();
    ASSERT_GT(size, 0) << "column " << k;
    EXPECT_LT((at.jacobian.col(k) - differences.col(k)).cwiseAbs().maxCoeff(), 1e-5 * size) << "column " << k;
  }
  // At t = 0 the residual depends on the rates one to one.
  EXPECT_NEAR(at.jacobian(0, 3), 1.0, 1e-12);
  EXPECT_NEAR(at.jacobian(1, 4), 1.0, 1e-12);
}

INSTANTIATE_TEST_SUITE_P(WithAndWithoutAerodynamics, PassiveJacobian, ::testing::Bool());

}  // namespace
}  // namespace orbitlab::attitude
