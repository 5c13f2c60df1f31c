#include "engine/relative/passive_flight.h"

#include <vector>

#include <gtest/gtest.h>

#include "engine/core/constants.h"
#include "tests/support/seed001_orbits.h"

namespace orbitlab::relative {
namespace {

using Eigen::Vector3d;
using constants::kDegToRad;

orbit::ForceModel point_mass() {
  orbit::ForceModelSettings s;
  s.gravity = orbit::ForceModelSettings::Gravity::kPointMass;
  return orbit::ForceModel(s);
}

using testing::s1_circular_500km;
using testing::s1_molniya;

RelativeState matched(const orbit::ForceModel& forces, const TargetOrbit& o, const Vector3d& rho) {
  return {rho, energy_matched_velocity(target_polar(o, forces.mu()), rho, 0, forces.mu())};
}

// In a central field the energy-matched trajectory is closed: (1.5) holds indefinitely by both
// measures, while the Hill start drifts out of it within days and leaves the region (1.6).
TEST(PassiveFlight, CentralFieldKeepsTheEnergyMatchedTrajectoryAndLosesTheHillOne) {
  const orbit::ForceModel forces = point_mass();
  const TargetOrbit o = s1_circular_500km(0);
  const Vector3d rho(5000, 0, 0);
  const auto all = [](const PassiveSample&) { return true; };
  const PassiveFlightResult kept = run_passive_flight(forces, o, matched(forces, o, rho), {}, 10 * 86400.0, 3600, false, all);
  EXPECT_FALSE(kept.t_star_s.has_value());
  // The osculating HCW centre wobbles by 22 m (0.0022 of 10 km) within each revolution — the
  // nonlinearity at 5 km — and does not drift: the same maximum after 0.1 and 10 days.
  EXPECT_LT(kept.max_deformation, 3e-3);
  EXPECT_FALSE(kept.region_exit_s.has_value());
  EXPECT_NEAR(kept.nominal.rho_min_m, 5000, 1);
  EXPECT_NEAR(kept.nominal.rho_max_m, 10000, 5);  // the 2:1 ellipse

  const RelativeState hill{rho, hill_velocity(target_polar(o, forces.mu()), rho)};
  const PassiveFlightResult lost = run_passive_flight(forces, o, hill, {}, 10 * 86400.0, 3600, false, all);
  ASSERT_TRUE(lost.t_star_s.has_value());
  EXPECT_LT(*lost.t_star_s, 10 * 86400.0);
  EXPECT_TRUE(lost.region_exit_s.has_value());

  const TargetOrbit heo = s1_molniya(40);
  const PassiveFlightResult heo_kept =
      run_passive_flight(forces, heo, matched(forces, heo, rho), {}, 10 * 86400.0, 3600, true, all);
  EXPECT_EQ(heo_kept.measure, DeformationMeasure::kRevolutionSize);
  EXPECT_FALSE(heo_kept.t_star_s.has_value());
  EXPECT_LT(heo_kept.max_deformation, 2e-3);
}

// Samples at 0, dt, 2 dt, ..., the duration; the callback can stop the run; stop_at_t_star
// ends it with a last sample at t*.
TEST(PassiveFlight, SamplesOnTheGridAndStopsWhenAsked) {
  const orbit::ForceModel forces = point_mass();
  const TargetOrbit o = s1_circular_500km(0);
  std::vector<double> times;
  const PassiveFlightResult r = run_passive_flight(forces, o, matched(forces, o, Vector3d(2000, 0, 0)), {}, 2500, 1000,
                                                   false, [&](const PassiveSample& s) {
                                                     times.push_back(s.t_s);
                                                     return true;
                                                   });
  EXPECT_EQ(times, (std::vector<double>{0, 1000, 2000, 2500}));
  EXPECT_EQ(r.duration_s, 2500);
  int calls = 0;
  const PassiveFlightResult stopped = run_passive_flight(forces, o, matched(forces, o, Vector3d(2000, 0, 0)), {}, 1e5, 100,
                                                         false, [&](const PassiveSample&) { return ++calls < 3; });
  EXPECT_TRUE(stopped.stopped);
  EXPECT_EQ(calls, 3);

  const RelativeState hill{Vector3d(5000, 0, 0), hill_velocity(target_polar(o, forces.mu()), Vector3d(5000, 0, 0))};
  double last = 0, last_deformation = 0;
  const PassiveFlightResult at_t_star = run_passive_flight(forces, o, hill, {}, 30 * 86400.0, 86400, true, [&](const PassiveSample& s) {
    last = s.t_s;
    last_deformation = s.deformation;
    return true;
  });
  ASSERT_TRUE(at_t_star.t_star_s.has_value());
  EXPECT_NEAR(last, *at_t_star.t_star_s, 10.0);  // the step in which (1.5) broke
  EXPECT_GT(last_deformation, 0.05);
}

}  // namespace
}  // namespace orbitlab::relative
