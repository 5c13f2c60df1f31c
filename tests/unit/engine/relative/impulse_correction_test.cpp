#include "engine/relative/impulse_correction.h"

#include <cmath>
#include <string>

#include <gtest/gtest.h>

#include "engine/core/constants.h"
#include "tests/support/seed001_orbits.h"

namespace orbitlab::relative {
namespace {

using Eigen::Vector3d;

orbit::ForceModel field(orbit::ForceModelSettings::Gravity gravity) {
  orbit::ForceModelSettings s;
  s.gravity = gravity;
  return orbit::ForceModel(s);
}

RelativeState matched(const orbit::ForceModel& f, const TargetOrbit& o, const Vector3d& rho) {
  return {rho, energy_matched_velocity(target_polar(o, f.mu()), rho, 0, f.mu())};
}

// The flight's pieces: an impulse changes rho' by itself; the target's polar state at t = 0 is
// the Keplerian one it started from.
TEST(TwoSpacecraftFlight, ImpulseAndPolarState) {
  const orbit::ForceModel j2 = field(orbit::ForceModelSettings::Gravity::kJ2);
  const TargetOrbit o = testing::s1_circular_500km(47.5);
  TwoSpacecraftFlight flight(j2, o, matched(j2, o, {5000, 0, 0}));
  const TargetPolar p = flight.target_polar();
  EXPECT_NEAR(p.theta_rad, 47.5 * constants::kDegToRad, 1e-12);
  EXPECT_NEAR(p.r_m, target_polar(o, j2.mu()).r_m, 1e-6);
  flight.step(10);
  const RelativeState before = flight.relative();
  flight.apply_impulse({0.3, -0.1, 0.05});
  const RelativeState after = flight.relative();
  EXPECT_NEAR((after.rho_dot_m_s - before.rho_dot_m_s - Vector3d(0.3, -0.1, 0.05)).norm(), 0, 1e-12);
  EXPECT_NEAR((after.rho_m - before.rho_m).norm(), 0, 1e-9);
}

// In a central field the energy-matched trajectory never deforms: no impulse is needed.
TEST(ImpulseMaintenance, CentralFieldNeedsNoImpulse) {
  const orbit::ForceModel pm = field(orbit::ForceModelSettings::Gravity::kPointMass);
  const TargetOrbit o = testing::s1_circular_500km(0);
  CorrectionSettings s;
  s.duration_s = 5 * 86400.0;
  const MaintenanceResult r = run_impulse_maintenance(pm, o, matched(pm, o, {5000, 0, 0}), s);
  EXPECT_TRUE(r.corrections.empty());
  EXPECT_EQ(r.end, MaintenanceEnd::kDuration);
  EXPECT_DOUBLE_EQ(r.duration_s, s.duration_s);
  EXPECT_NEAR(r.nominal.rho_max_m, 10000, 5);
}

// The maintenance's behaviour, whichever integrator flies it: the seeds' RK4, Adams 8 or RKF7(8)
// with dense output (events on the interpolant, a restart at each impulse).
class ImpulseMaintenanceByIntegrator : public ::testing::TestWithParam<FlightIntegrator> {
 protected:
  CorrectionSettings settings() const {
    CorrectionSettings s;
    s.flight.integrator = GetParam();
    s.flight.step_s = GetParam() == FlightIntegrator::kAdams8 ? 40 : 10;
    return s;
  }
};

// Under J2 away from theta_0*, (1.5) breaks within a day; the correction lands on a theta_0*,
// onto an energy-matched trajectory (its sizes close to the nominal's), with ΔV nearly along the
// local vertical; the budget and the impulse count end the mission.
TEST_P(ImpulseMaintenanceByIntegrator, CorrectsAtACriticalArgumentOntoTheOsculatingTrajectory) {
  const orbit::ForceModel j2 = field(orbit::ForceModelSettings::Gravity::kJ2);
  const TargetOrbit o = testing::s1_circular_500km(0);
  CorrectionSettings s = settings();
  s.duration_s = 10 * 86400.0;
  s.max_impulses = 3;
  const MaintenanceResult r = run_impulse_maintenance(j2, o, matched(j2, o, {5000, 0, 0}), s);
  ASSERT_EQ(r.corrections.size(), 3u);
  EXPECT_EQ(r.end, MaintenanceEnd::kImpulses);
  const auto critical = critical_arguments_of_latitude(o.inclination_rad);
  for (const Correction& c : r.corrections) {
    EXPECT_NEAR(c.theta_rad, critical[c.point - 1], 1e-6);
    EXPECT_GT(c.t_star_s, 0);
    EXPECT_LT(c.t_star_s, 86400);
    EXPECT_NEAR(c.sizes_after.rho_max_m / r.nominal.rho_max_m, 1, 0.1);
    EXPECT_LT(c.alpha_rad, 10 * constants::kDegToRad);
  }
  EXPECT_NEAR(r.total_delta_v_m_s, r.corrections[0].delta_v_m_s.norm() + r.corrections[1].delta_v_m_s.norm() +
                                       r.corrections[2].delta_v_m_s.norm(), 1e-12);

  s.budget_m_s = 0.5 * r.total_delta_v_m_s;
  const MaintenanceResult poor = run_impulse_maintenance(j2, o, matched(j2, o, {5000, 0, 0}), s);
  EXPECT_EQ(poor.end, MaintenanceEnd::kBudget);
  EXPECT_LE(poor.total_delta_v_m_s, s.budget_m_s);

  // SamSat-M-like: fixed 0.3 m/s to zenith.
  s.budget_m_s = 1e9;
  s.fixed_magnitude_m_s = 0.3;
  const MaintenanceResult fixed = run_impulse_maintenance(j2, o, matched(j2, o, {5000, 0, 0}), s);
  ASSERT_FALSE(fixed.corrections.empty());
  for (const Correction& c : fixed.corrections) {
    EXPECT_NEAR((c.delta_v_m_s - Vector3d(0.3, 0, 0)).norm(), 0, 1e-12);
    EXPECT_EQ(c.alpha_rad, 0);
  }
}

// The readings of (3.1)'s osculating trajectory are other impulses at the same points: HCW's
// drift-free condition and (2.8) with the target's nominal circular state each change the first
// correction's ΔV (by more than 0.1 %), not where or when it is made.
TEST_P(ImpulseMaintenanceByIntegrator, OsculatingTrajectoryReadingsAreOtherImpulses) {
  const orbit::ForceModel j2 = field(orbit::ForceModelSettings::Gravity::kJ2);
  const TargetOrbit o = testing::s1_circular_500km(0);
  CorrectionSettings s = settings();
  s.duration_s = 3 * 86400.0;
  s.max_impulses = 1;
  const auto first = [&](const CorrectionSettings& t) {
    const MaintenanceResult r = run_impulse_maintenance(j2, o, matched(j2, o, {5000, 0, 0}), t);
    EXPECT_EQ(r.corrections.size(), 1u);
    return r.corrections.empty() ? Correction{} : r.corrections[0];
  };
  const Correction energy = first(s);
  CorrectionSettings hill = s;
  hill.hill_drift_free = true;
  CorrectionSettings nominal = s;
  nominal.nominal_target_radius_m = target_polar(o, j2.mu()).r_m;
  for (const Correction& other : {first(hill), first(nominal)}) {
    EXPECT_EQ(other.point, energy.point);
    EXPECT_NEAR(other.t_s, energy.t_s, 1e-6);
    EXPECT_GT((other.delta_v_m_s - energy.delta_v_m_s).norm(), 1e-3 * energy.delta_v_m_s.norm());
  }
}

// Points A-D: the impulse lands where the flight crosses the nominal ellipse (A entering, B
// leaving) or the local vertical (C zenith side, D nadir side).
TEST_P(ImpulseMaintenanceByIntegrator, PointsOnTheNominalAndOnTheLocalVertical) {
  const orbit::ForceModel j2 = field(orbit::ForceModelSettings::Gravity::kJ2);
  const TargetOrbit o = testing::s1_circular_500km(0);
  CorrectionSettings s = settings();
  s.duration_s = 5 * 86400.0;
  s.max_impulses = 3;
  for (const auto points : {CorrectionPoints::kNominalCrossings, CorrectionPoints::kLocalVertical}) {
    s.points = points;
    for (int point : {1, 2}) {
      s.fixed_point = point;
      const MaintenanceResult r = run_impulse_maintenance(j2, o, matched(j2, o, {5000, 0, 0}), s);
      ASSERT_EQ(r.corrections.size(), 3u) << point;
      for (const Correction& c : r.corrections) {
        const Vector3d& p = c.position_m;
        if (points == CorrectionPoints::kLocalVertical) {
          EXPECT_LT(std::abs(p.y()), 0.05) << point;  // 1 ms of relative motion
          EXPECT_EQ(p.x() > 0, point == 1);
        } else {
          // On the nominal's ellipse (centre about the target, semi-axes rho*min, rho*max).
          const double g = std::pow(p.x() / r.nominal.rho_min_m, 2) + std::pow(p.y() / r.nominal.rho_max_m, 2) - 1;
          EXPECT_LT(std::abs(g), 2e-3) << point;
        }
        EXPECT_LT(c.alpha_rad, 10 * constants::kDegToRad);
      }
    }
  }
}

// Samples are those of the flight actually flown: in time order, one per interval, none from the
// revolutions explored and abandoned.
TEST_P(ImpulseMaintenanceByIntegrator, SamplesFollowTheFlightFlown) {
  const orbit::ForceModel j2 = field(orbit::ForceModelSettings::Gravity::kJ2);
  const TargetOrbit o = testing::s1_circular_500km(0);
  CorrectionSettings s = settings();
  s.duration_s = 3 * 86400.0;
  s.max_impulses = 2;
  std::vector<double> times;
  const MaintenanceResult r = run_impulse_maintenance(j2, o, matched(j2, o, {5000, 0, 0}), s, 600, [&](const PassiveSample& p) {
    times.push_back(p.t_s);
    return true;
  });
  ASSERT_FALSE(times.empty());
  EXPECT_EQ(times.front(), 0);
  for (std::size_t k = 1; k < times.size(); ++k) EXPECT_NEAR(times[k] - times[k - 1], 600, 10) << k;
  EXPECT_LE(times.back(), r.duration_s + 1e-6);
}

INSTANTIATE_TEST_SUITE_P(Integrators, ImpulseMaintenanceByIntegrator,
                         ::testing::Values(FlightIntegrator::kRk4, FlightIntegrator::kAdams8, FlightIntegrator::kRkf78),
                         [](const auto& info) {
                           return info.param == FlightIntegrator::kRk4 ? std::string("Rk4")
                                  : info.param == FlightIntegrator::kAdams8 ? std::string("Adams8")
                                                                            : std::string("Rkf78");
                         });

// The dense-output paths make the same corrections as the seeds' RK4 at 10 s: the same points
// on the same revolutions, at the same instants (the crossings depend on the target's motion
// alone; RK4 lands on them by re-stepping, the dense ones on the interpolant) and the same ΔV to
// 1e-4 m/s (the inspectors differ by ~1e-3 m after days, RK4's own error); t* within RK4's 10 s
// step (RK4 ends a stretch at the step that breaks (1.5), the others bisect).
TEST(ImpulseMaintenance, DenseIntegratorsMakeTheSeedsRk4Corrections) {
  const orbit::ForceModel j2 = field(orbit::ForceModelSettings::Gravity::kJ2);
  const TargetOrbit o = testing::s1_circular_500km(0);
  for (const auto points : {CorrectionPoints::kCriticalArguments, CorrectionPoints::kLocalVertical}) {
    CorrectionSettings s;
    s.duration_s = 6 * 86400.0;
    s.max_impulses = 4;
    s.points = points;
    const MaintenanceResult rk4 = run_impulse_maintenance(j2, o, matched(j2, o, {5000, 0, 0}), s);
    ASSERT_EQ(rk4.corrections.size(), 4u);
    for (const auto integrator : {FlightIntegrator::kAdams8, FlightIntegrator::kRkf78}) {
      s.flight.integrator = integrator;
      s.flight.step_s = integrator == FlightIntegrator::kAdams8 ? 40 : 10;
      const MaintenanceResult dense = run_impulse_maintenance(j2, o, matched(j2, o, {5000, 0, 0}), s);
      ASSERT_EQ(dense.corrections.size(), rk4.corrections.size());
      EXPECT_NEAR(dense.initial_t_star_s, rk4.initial_t_star_s, 10);
      for (std::size_t k = 0; k < rk4.corrections.size(); ++k) {
        const Correction &a = rk4.corrections[k], &b = dense.corrections[k];
        EXPECT_EQ(b.point, a.point) << k;
        EXPECT_NEAR(b.t_s, a.t_s, 0.01) << k;
        EXPECT_LT((b.delta_v_m_s - a.delta_v_m_s).norm(), 1e-4) << k;
        EXPECT_NEAR(b.t_star_s, a.t_star_s, 10) << k;
      }
      s.flight.integrator = FlightIntegrator::kRk4;
      s.flight.step_s = 10;
    }
  }
}

}  // namespace
}  // namespace orbitlab::relative
