// Validation of seed 001 (Shcherbakov), section 2.3: passive flight under J2 by the methodology
// (1.2), the technical stability time t* of (1.5) (deformation measures as documented in
// engine/relative/passive_flight.h; threshold 0.05) and its dependence on theta_0.
// Scans are capped at 70 days, as in the thesis ("t* exceeds the 70 days considered"). Every
// check runs with the seeds' RK4 at 10 s and with RKF7(8) (issue 17): the same verdicts.
#include <gtest/gtest.h>

#include "engine/core/constants.h"
#include "engine/relative/passive_flight.h"
#include "tests/support/seed001_orbits.h"

namespace orbitlab::relative {
namespace {

using Eigen::Vector3d;
using constants::kDegToRad;
using constants::kRadToDeg;
constexpr double kDay = 86400;

const orbit::ForceModel& j2() {
  static const orbit::ForceModel forces{orbit::ForceModelSettings{}};  // J2, no drag, no Moon
  return forces;
}

// t* in days from rho0 = (5 km, 0, 0) with (2.8), capped at 70 days (returned as 70).
double t_star_days(TargetOrbit o, double theta0_deg, FlightIntegrator integrator) {
  o.arg_latitude_rad = theta0_deg * kDegToRad;
  const Vector3d rho(5000, 0, 0);
  const TargetPolar p = target_polar(o, j2().mu());
  const RelativeState rel{rho, energy_matched_velocity(p, rho, 0, j2().mu())};
  PassiveFlightSettings settings;
  settings.integrator = integrator;
  const PassiveFlightResult r = run_passive_flight(j2(), o, rel, settings, 70 * kDay, kDay, true,
                                                   [](const PassiveSample&) { return true; });
  return r.t_star_s ? *r.t_star_s / kDay : 70.0;
}

// Fig 2.14 (H = 500 km, i = 51.6 deg, rho0 = (5 km, 0, 0), rho0' = (0, -11.08, 0) m/s): forming
// the trajectory at any of the four theta_0* keeps (1.5) beyond 70 days; away from them t* is
// far shorter. Measured: > 70 days at all four; 0.24, 0.32 and 0.29 days at 0, 20 and 90 deg.
class S1PassiveFlight : public ::testing::TestWithParam<FlightIntegrator> {
 protected:
  double t_star(const TargetOrbit& o, double theta0_deg) const { return t_star_days(o, theta0_deg, GetParam()); }
};

TEST_P(S1PassiveFlight, Fig214TechnicalStabilityExceedsSeventyDaysOnlyAtTheCriticalArguments) {
  const TargetOrbit o = testing::s1_circular_500km(0);
  for (double theta : critical_arguments_of_latitude(o.inclination_rad)) {
    EXPECT_GE(t_star(o, theta * kRadToDeg), 70.0) << theta * kRadToDeg;
  }
  for (double theta : {0.0, 20.0, 90.0}) EXPECT_LT(t_star(o, theta), 5.0) << theta;
}

// Figs 2.15 (Molniya: 497 km, e 0.74, i 63.4, omega 270 deg) and 2.16 (GTO: 200 km, e 0.73,
// i 51.6, omega 0): the t*(theta_0) maxima fall near the theta_0* of (2.12). Checked: at every
// theta_0* t* exceeds t* 20 deg on either side. Measured (Molniya) 26.7, 26.2, 32.1, 34.6 days at
// 40, 140, 220, 320 deg against 1-21 days 20 deg away; GTO 16.6, > 70, 33, 14 days against 1-25.
TEST_P(S1PassiveFlight, Figs215And216TechnicalStabilityPeaksNearTheCriticalArgumentsOnHighlyEllipticOrbits) {
  for (const TargetOrbit& o : {testing::s1_molniya(0), testing::s1_gto(0)}) {
    for (double theta : critical_arguments_of_latitude(o.inclination_rad)) {
      const double deg = theta * kRadToDeg;
      const double at = t_star(o, deg);
      EXPECT_GE(at, t_star(o, deg - 20)) << "e " << o.eccentricity << ", theta0* " << deg;
      EXPECT_GE(at, t_star(o, deg + 20)) << "e " << o.eccentricity << ", theta0* " << deg;
      EXPECT_GT(at, 10.0) << "e " << o.eccentricity << ", theta0* " << deg;
    }
  }
}

INSTANTIATE_TEST_SUITE_P(Integrators, S1PassiveFlight, ::testing::Values(FlightIntegrator::kRk4, FlightIntegrator::kRkf78),
                         [](const auto& info) { return info.param == FlightIntegrator::kRk4 ? "Rk4" : "Rkf78"; });

}  // namespace
}  // namespace orbitlab::relative
