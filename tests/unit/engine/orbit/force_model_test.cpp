#include "engine/orbit/force_model.h"

#include <gtest/gtest.h>

#include "engine/core/constants.h"
#include "engine/core/kepler.h"

namespace orbitlab::orbit {
namespace {

ForceModelSettings seed000_forces() {
  ForceModelSettings s;
  s.gravity = ForceModelSettings::Gravity::kSphericalHarmonics;
  s.degree = s.order = 16;
  s.epoch_utc = time::moscow_decree_to_utc({2007, 9, 21, 12, 10, 34});  // S0 section 1
  DragSettings drag;
  drag.atmosphere.kind = environment::AtmosphereKind::kGost2004;
  drag.atmosphere.weather = {150, 150, environment::kp_from_ap(12), false};
  drag.cd_area_over_mass_m2_kg = 1.81e-3;
  s.drag = drag;
  return s;
}

frames::State seed000_state(double mu) {
  kepler::Elements el;
  el.semi_major_axis_m = constants::kEarthEquatorialRadius_m + 425e3;
  el.eccentricity = 25e3 / el.semi_major_axis_m;
  el.inclination_rad = 63 * constants::kDegToRad;
  el.raan_rad = 164 * constants::kDegToRad;
  el.arg_perigee_rad = 53.5 * constants::kDegToRad;
  el.arg_latitude_rad = 0;
  const kepler::CartesianState s = kepler::state_from_elements(el, mu);
  return {s.r_m, s.v_m_s};
}

frames::State propagate(const ForceModel& forces, Formulation f, double duration, double step,
                        IntegratorSettings::Kind kind = IntegratorSettings::Kind::kRk4) {
  IntegratorSettings integrator;
  integrator.kind = kind;
  integrator.step_s = step;
  integrator.rel_tolerance = 1e-13;
  integrator.abs_tolerance = 1e-9;
  CenterOfMassPropagator p(forces, f, seed000_state(forces.mu()), integrator);
  while (p.time() < duration) p.step(duration);
  return p.state_at(duration);
}

// The two formulations of the seeds (S1: inertial; S0: Greenwich, with Coriolis and centrifugal
// terms) integrate different equations for the same motion. With 5 s RK4 steps each is within
// ~2 cm of the exact solution after a day (h^4 scaling of the 10 s benchmark's 0.5 m), so they
// must agree to well under a metre (measured: 6 mm); a wrong sign in either fictitious force
// gives kilometres.
TEST(CenterOfMassPropagator, InertialAndGreenwichFormulationsAgree) {
  const ForceModel forces(seed000_forces());
  const frames::State inertial = propagate(forces, Formulation::kInertial, 86400, 5);
  const frames::State greenwich = propagate(forces, Formulation::kGreenwich, 86400, 5);
  EXPECT_LT((inertial.r - greenwich.r).norm(), 0.2);
  EXPECT_LT((inertial.v - greenwich.v).norm(), 2e-4);
}

// The adaptive RKF7(8) at rel_tol 1e-13 is the "tighter run" for the RK4 results: on the full
// seed-000 model the two agree after a day to the RK4 error measured by the benchmark (~2 cm at
// 5 s steps), and the Greenwich formulation agrees with the inertial one under RKF78 too.
TEST(CenterOfMassPropagator, AdaptiveRkf78AgreesWithFineRk4) {
  const ForceModel forces(seed000_forces());
  const frames::State rk4 = propagate(forces, Formulation::kInertial, 86400, 5);
  const frames::State rkf78 =
      propagate(forces, Formulation::kInertial, 86400, 60, IntegratorSettings::Kind::kRkf78);
  const frames::State rkf78_greenwich =
      propagate(forces, Formulation::kGreenwich, 86400, 60, IntegratorSettings::Kind::kRkf78);
  RecordProperty("rk4_vs_rkf78_m", std::to_string((rk4.r - rkf78.r).norm()));
  EXPECT_LT((rk4.r - rkf78.r).norm(), 0.1);
  EXPECT_LT((rkf78_greenwich.r - rkf78.r).norm(), 0.05);
}

TEST(CenterOfMassPropagator, GreenwichStateRoundTripsAtTheStart) {
  const ForceModel forces(seed000_forces());
  const frames::State start = seed000_state(forces.mu());
  const CenterOfMassPropagator p(forces, Formulation::kGreenwich, start, IntegratorSettings{});
  EXPECT_LT((p.state_at(0).r - start.r).norm(), 1e-8);
  EXPECT_LT((p.state_at(0).v - start.v).norm(), 1e-11);
}

// Drag removes energy: over one revolution the energy integral falls, at about the rate
// rho B v^3 / 2 for the seed-000 spacecraft (~1e-3 J/kg per second, order of magnitude only).
TEST(ForceModel, DragDrainsTheEnergyIntegral) {
  ForceModelSettings settings = seed000_forces();
  const ForceModel with_drag(settings);
  settings.drag.reset();
  const ForceModel without_drag(settings);
  const frames::State a = propagate(with_drag, Formulation::kInertial, 5600, 10);
  const frames::State b = propagate(without_drag, Formulation::kInertial, 5600, 10);
  const double loss = without_drag.energy_integral(5600, b.r, b.v) - with_drag.energy_integral(5600, a.r, a.v);
  EXPECT_GT(loss, 0.5);
  EXPECT_LT(loss, 50.0);
}

}  // namespace
}  // namespace orbitlab::orbit
