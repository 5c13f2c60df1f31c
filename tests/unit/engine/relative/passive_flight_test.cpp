#include "engine/relative/passive_flight.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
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
// Both integrators: the seeds' RK4 at 10 s and RKF7(8) with dense output.
class PassiveFlightByIntegrator : public ::testing::TestWithParam<FlightIntegrator> {
 protected:
  PassiveFlightSettings settings() const {
    PassiveFlightSettings s;
    s.integrator = GetParam();
    if (GetParam() == FlightIntegrator::kAdams8) s.step_s = 40;
    return s;
  }
};

TEST_P(PassiveFlightByIntegrator, CentralFieldKeepsTheEnergyMatchedTrajectoryAndLosesTheHillOne) {
  const orbit::ForceModel forces = point_mass();
  const TargetOrbit o = s1_circular_500km(0);
  const Vector3d rho(5000, 0, 0);
  const auto all = [](const PassiveSample&) { return true; };
  const PassiveFlightResult kept = run_passive_flight(forces, o, matched(forces, o, rho), settings(), 10 * 86400.0, 3600, false, all);
  EXPECT_FALSE(kept.t_star_s.has_value());
  // The osculating HCW centre wobbles by 22 m (0.0022 of 10 km) within each revolution — the
  // nonlinearity at 5 km — and does not drift: the same maximum after 0.1 and 10 days.
  EXPECT_LT(kept.max_deformation, 3e-3);
  EXPECT_FALSE(kept.region_exit_s.has_value());
  EXPECT_NEAR(kept.nominal.rho_min_m, 5000, 1);
  EXPECT_NEAR(kept.nominal.rho_max_m, 10000, 5);  // the 2:1 ellipse

  const RelativeState hill{rho, hill_velocity(target_polar(o, forces.mu()), rho)};
  const PassiveFlightResult lost = run_passive_flight(forces, o, hill, settings(), 10 * 86400.0, 3600, false, all);
  ASSERT_TRUE(lost.t_star_s.has_value());
  EXPECT_LT(*lost.t_star_s, 10 * 86400.0);
  EXPECT_TRUE(lost.region_exit_s.has_value());

  const TargetOrbit heo = s1_molniya(40);
  const PassiveFlightResult heo_kept =
      run_passive_flight(forces, heo, matched(forces, heo, rho), settings(), 10 * 86400.0, 3600, true, all);
  EXPECT_EQ(heo_kept.measure, DeformationMeasure::kRevolutionSize);
  EXPECT_FALSE(heo_kept.t_star_s.has_value());
  EXPECT_LT(heo_kept.max_deformation, 2e-3);
}

// Samples at 0, dt, 2 dt, ..., the duration; the callback can stop the run; stop_at_t_star
// ends it with a last sample at t*.
TEST_P(PassiveFlightByIntegrator, SamplesOnTheGridAndStopsWhenAsked) {
  const orbit::ForceModel forces = point_mass();
  const TargetOrbit o = s1_circular_500km(0);
  std::vector<double> times;
  const PassiveFlightResult r = run_passive_flight(forces, o, matched(forces, o, Vector3d(2000, 0, 0)), settings(), 2500, 1000,
                                                   false, [&](const PassiveSample& s) {
                                                     times.push_back(s.t_s);
                                                     return true;
                                                   });
  EXPECT_EQ(times, (std::vector<double>{0, 1000, 2000, 2500}));
  EXPECT_EQ(r.duration_s, 2500);
  int calls = 0;
  const PassiveFlightResult stopped = run_passive_flight(forces, o, matched(forces, o, Vector3d(2000, 0, 0)), settings(), 1e5, 100,
                                                         false, [&](const PassiveSample&) { return ++calls < 3; });
  EXPECT_TRUE(stopped.stopped);
  EXPECT_EQ(calls, 3);

  const RelativeState hill{Vector3d(5000, 0, 0), hill_velocity(target_polar(o, forces.mu()), Vector3d(5000, 0, 0))};
  double last = 0, last_deformation = 0;
  const PassiveFlightResult at_t_star = run_passive_flight(forces, o, hill, settings(), 30 * 86400.0, 86400, true, [&](const PassiveSample& s) {
    last = s.t_s;
    last_deformation = s.deformation;
    return true;
  });
  ASSERT_TRUE(at_t_star.t_star_s.has_value());
  EXPECT_NEAR(last, *at_t_star.t_star_s, 60.0);  // the step (RK4) or monitor interval (RKF78) in which (1.5) broke
  EXPECT_GT(last_deformation, 0.05);
}

INSTANTIATE_TEST_SUITE_P(Integrators, PassiveFlightByIntegrator,
                         ::testing::Values(FlightIntegrator::kRk4, FlightIntegrator::kRkf78, FlightIntegrator::kAdams8),
                         [](const auto& info) {
                           return info.param == FlightIntegrator::kRk4 ? "Rk4" : info.param == FlightIntegrator::kRkf78 ? "Rkf78" : "Adams8";
                         });

const orbit::ForceModel& j2() {
  static const orbit::ForceModel forces{orbit::ForceModelSettings{}};  // J2, no drag, no Moon
  return forces;
}

// The relative state of the a = 10 km ellipse under J2 over two days, every hour, against RK4 at
// 1 s (its truncation error ~(10/1)^4 = 1e4 times below RK4 at 10 s; ~1e-4 m of rounding):
// RKF7(8) at its default tolerance and Adams-Bashforth-Moulton 8 at 40 s stay within 1 mm and
// 1e-6 m/s, as RK4 at 10 s does (8e-4 m), with far fewer derivatives. Measured: RKF78 9e-5 m on
// 1872 steps (13 derivatives each), Adams 40 s 4.8e-4 m on 4320 (2 each; at 60 s 1.3e-2 m).
TEST(DenseTwoSpacecraftFlights, FollowAFineRk4) {
  const TargetOrbit o = s1_circular_500km(47.5);
  const RelativeState start = matched(j2(), o, Vector3d(5000, 0, 0));
  TwoSpacecraftFlight fine(j2(), o, start), seeds(j2(), o, start);
  AdaptiveTwoSpacecraftFlight adaptive(j2(), o, start, 1e-12, 10, 5677.0 / 24);
  MultistepTwoSpacecraftFlight multistep(j2(), o, start, 40);
  double worst[2] = {0, 0}, worst_velocity[2] = {0, 0}, worst_seeds = 0;
  for (int hour = 1; hour <= 48; ++hour) {
    const double t = hour * 3600.0;
    while (fine.time() < t - 1e-9) fine.step(1);
    while (seeds.time() < t - 1e-9) seeds.step(10);
    while (adaptive.time() < t) adaptive.advance(t + 3600);
    while (multistep.time() < t) multistep.advance(t);
    const RelativeState f = fine.relative();
    const FlightInstant at[2] = {adaptive.at(t), multistep.at(t)};
    for (int k = 0; k < 2; ++k) {
      worst[k] = std::max(worst[k], (at[k].relative.rho_m - f.rho_m).norm());
      worst_velocity[k] = std::max(worst_velocity[k], (at[k].relative.rho_dot_m_s - f.rho_dot_m_s).norm());
    }
    worst_seeds = std::max(worst_seeds, (seeds.relative().rho_m - f.rho_m).norm());
  }
  for (int k = 0; k < 2; ++k) {
    EXPECT_LT(worst[k], 1e-3) << k;
    EXPECT_LT(worst_velocity[k], 1e-6) << k;
  }
  EXPECT_LT(adaptive.steps(), 48 * 3600 / 60);  // longer steps than Adams's, 13 derivatives each
  EXPECT_EQ(multistep.steps(), 48u * 90u);
  std::printf("against RK4 at 1 s: RKF78 %.2e m, %.2e m/s (%zu steps); Adams 40 s %.2e m, %.2e m/s; RK4 10 s %.2e m\n",
              worst[0], worst_velocity[0], adaptive.steps(), worst[1], worst_velocity[1], worst_seeds);
}

// Between steps the interpolant gives what a step landing on that instant gives.
TEST(DenseTwoSpacecraftFlights, DenseOutputMatchesAStepToTheInstant) {
  const TargetOrbit o = s1_circular_500km(47.5);
  const RelativeState start = matched(j2(), o, Vector3d(5000, 0, 0));
  AdaptiveTwoSpacecraftFlight a(j2(), o, start, 1e-12, 10, 5677.0 / 24);
  for (int k = 0; k < 10; ++k) a.advance(1e6);
  const double inside = a.step_start() + 0.37 * (a.time() - a.step_start());
  AdaptiveTwoSpacecraftFlight b(j2(), o, start, 1e-12, 10, 5677.0 / 24);
  while (b.time() < inside) b.advance(inside);
  const FlightInstant interpolated = a.at(inside), stepped = b.now();
  EXPECT_EQ(stepped.t_s, inside);
  EXPECT_LT((interpolated.relative.rho_m - stepped.relative.rho_m).norm(), 1e-4);
  EXPECT_LT((interpolated.relative.rho_dot_m_s - stepped.relative.rho_dot_m_s).norm(), 3e-7);
  EXPECT_LT((interpolated.target.r - stepped.target.r).norm(), 0.05);
  EXPECT_NEAR(interpolated.rate_rad_s, stepped.rate_rad_s, 1e-12);
}

// A restart from the interpolated state inside a step (what an impulse at an event does) goes on
// as the flight would have: the whole state at the instant agrees with the relative one, and a
// day later the restarted flights are within a millimetre of the uninterrupted ones.
TEST(DenseTwoSpacecraftFlights, RestartInsideAStepGoesOnAsBefore) {
  const TargetOrbit o = s1_circular_500km(47.5);
  const RelativeState start = matched(j2(), o, Vector3d(5000, 0, 0));
  AdaptiveTwoSpacecraftFlight a(j2(), o, start, 1e-12, 10, 5677.0 / 24), a_restarted = a;
  MultistepTwoSpacecraftFlight m(j2(), o, start, 40), m_restarted = m;
  for (int k = 0; k < 20; ++k) {
    a_restarted.advance(1e6);
    m_restarted.advance(1e6);
  }
  const auto restart_inside = [](auto& flight) {
    const double t = flight.step_start() + 0.37 * (flight.time() - flight.step_start());
    const FlightState y = flight.state_at(t);
    const FlightInstant i = flight.at(t);
    const frames::State osk = frames::s1_orbital_frame({y.segment<3>(0), y.segment<3>(3)})
                                  .from_parent({y.segment<3>(6), y.segment<3>(9)});
    EXPECT_LT((osk.r - i.relative.rho_m).norm(), 1e-4);  // RKF7(8)'s is stepped to, its interpolant's 1e-4 m
    EXPECT_LT((osk.v - i.relative.rho_dot_m_s).norm(), 3e-7);
    flight.restart(t, y);
    EXPECT_EQ(flight.time(), t);
  };
  restart_inside(a_restarted);
  restart_inside(m_restarted);
  const std::size_t steps_before = m_restarted.steps();
  const double t = 86400;
  while (a.time() < t) a.advance(t);
  while (a_restarted.time() < t) a_restarted.advance(t);
  while (m.time() < t) m.advance(t);
  while (m_restarted.time() < t) m_restarted.advance(t);
  EXPECT_LT((a_restarted.at(t).relative.rho_m - a.at(t).relative.rho_m).norm(), 1e-3);
  EXPECT_LT((m_restarted.at(t).relative.rho_m - m.at(t).relative.rho_m).norm(), 1e-3);
  EXPECT_GT(m_restarted.steps(), steps_before);  // counted across the restart
}

// Adams has no step control to notice a blown-up state: it says so, as RK4's step does.
TEST(DenseTwoSpacecraftFlights, NonFiniteStateIsAnError) {
  const TargetOrbit o = s1_circular_500km(47.5);
  MultistepTwoSpacecraftFlight m(j2(), o, matched(j2(), o, Vector3d(5000, 0, 0)), 40);
  for (int k = 0; k < 8; ++k) m.advance(1e6);
  FlightState y = m.state_at(m.time());
  y(6) = std::nan("");
  m.restart(m.time(), y);
  EXPECT_THROW(for (int k = 0; k < 10; ++k) m.advance(1e6), std::runtime_error);
}

// Under J2 the Hill start (2.9) breaks (1.5) within hours; the dense-output integrators place
// t* within a second of the seeds' RK4 (which interpolates linearly across its 10 s step; they
// bisect the interpolant).
TEST(DensePassiveFlight, FindsTheSameTStarAsTheSeedsRk4) {
  const TargetOrbit o = s1_circular_500km(0);
  const Vector3d rho(5000, 0, 0);
  const RelativeState hill{rho, hill_velocity(target_polar(o, j2().mu()), rho)};
  const auto all = [](const PassiveSample&) { return true; };
  const PassiveFlightResult seeds = run_passive_flight(j2(), o, hill, {}, 5 * 86400.0, 86400, true, all);
  ASSERT_TRUE(seeds.t_star_s);
  for (const FlightIntegrator integrator : {FlightIntegrator::kRkf78, FlightIntegrator::kAdams8}) {
    PassiveFlightSettings dense;
    dense.integrator = integrator;
    if (integrator == FlightIntegrator::kAdams8) dense.step_s = 40;
    const PassiveFlightResult a = run_passive_flight(j2(), o, hill, dense, 5 * 86400.0, 86400, true, all);
    ASSERT_TRUE(a.t_star_s);
    EXPECT_NEAR(*a.t_star_s, *seeds.t_star_s, 1.0);
    // A trial that only needs t* (monitor_after_t_star = false) gets the same one and runs on.
    dense.monitor_after_t_star = false;
    const PassiveFlightResult c = run_passive_flight(j2(), o, hill, dense, 5 * 86400.0, 5 * 86400.0, false, all);
    ASSERT_TRUE(c.t_star_s);
    EXPECT_EQ(*c.t_star_s, *a.t_star_s);
    EXPECT_EQ(c.duration_s, 5 * 86400.0);
  }
}

}  // namespace
}  // namespace orbitlab::relative
