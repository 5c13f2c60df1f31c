#include "engine/orbit/force_model.h"

#include <stdexcept>

#include <gtest/gtest.h>

#include <Eigen/Geometry>

#include "engine/core/constants.h"
#include "engine/core/kepler.h"
#include "engine/orbit/greenwich_track.h"

namespace orbitlab::orbit {
namespace {

ForceModelSettings seed000_forces() {
  ForceModelSettings s;
  s.gravity = ForceModelSettings::Gravity::kSphericalHarmonics;
  s.degree = s.order = 16;
  s.epoch_utc = time::moscow_decree_to_utc({2007, 9, 21, 12, 10, 34});  // S0 section 1
  DragSettings drag;
  drag.atmosphere.kind = environment::AtmosphereKind::kGost2004;
  drag.atmosphere.weather.kp = environment::kp_from_ap(12);  // S0: F10.7 = F81 = 150, Ap = 12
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

// The hourly Sun table: within 1e-7 of the series (the chord of 0.04 deg of arc is 7e-8 off
// it) anywhere inside its span, so the density and the drag barely move; the series itself
// beyond the span. A table that interpolated wrongly (a node off by one hour) is 1e-3 off.
TEST(ForceModel, TabulatedSunFollowsTheSeries) {
  ForceModelSettings settings = seed000_forces();
  settings.sun = true;
  const ForceModel series(settings);
  settings.sun_table_span_s = 3 * 86400.0;
  const ForceModel tabulated(settings);
  const frames::State s = seed000_state(series.mu());
  for (double t : {0.0, 1234.5, 3600.0, 86400.0 + 1799.0, 3 * 86400.0 - 1.0}) {
    const Eigen::Vector3d a = series.third_bodies(t).sun_eci, b = tabulated.third_bodies(t).sun_eci;
    EXPECT_LT((a - b).norm(), 1e-7 * a.norm()) << t;
    EXPECT_NEAR(tabulated.density(t, s.r) / series.density(t, s.r), 1.0, 1e-8) << t;
  }
  const double beyond = 3 * 86400.0 + 7200.0;
  EXPECT_EQ(series.third_bodies(beyond).sun_eci, tabulated.third_bodies(beyond).sun_eci);
  // A century asks for 876 000 nodes; the table stops at 401 days and the series goes on.
  settings.sun_table_span_s = 100 * 365.25 * 86400.0;
  const ForceModel century(settings);
  EXPECT_EQ(century.sun_table_nodes(), 401u * 24u + 2u);
  const double later = 50 * 365.25 * 86400.0;
  EXPECT_EQ(series.third_bodies(later).sun_eci, century.third_bodies(later).sun_eci);
}

// The multi-rate orbit (fixed-size RKF7(8) in the Greenwich frame, Hermite between steps)
// against odeint's RKF7(8) of the same force model: within 1 cm after a day at rel. tolerance
// 1e-13 (measured ~1 mm), also between steps; asking for a passed instant is refused.
TEST(GreenwichTrack, AgreesWithTheGeneralAdaptivePropagator) {
  const ForceModel forces(seed000_forces());
  const frames::State eci = seed000_state(forces.mu());
  const Eigen::Matrix3d m = forces.eci_to_ecef(0);
  const Eigen::Vector3d earth_rate(0, 0, frames::kEarthRotationRate_rad_s);
  Vector6 greenwich;
  greenwich << m * eci.r, m * eci.v - earth_rate.cross(m * eci.r);
  integrate::EmbeddedRk78Settings settings;
  settings.abs_tolerance = 1e-9;
  settings.rel_tolerance = 1e-13;
  GreenwichTrack track(forces, greenwich, settings);
  for (double t : {1234.5, 43200.0, 86400.0 - 17.0, 86400.0}) {
    const frames::State reference = propagate(forces, Formulation::kGreenwich, t, 10, IntegratorSettings::Kind::kRkf78);
    Eigen::Vector3d r, v;
    track.at(t, r, v);
    const Eigen::Matrix3d back = forces.eci_to_ecef(t).transpose();
    EXPECT_LT((back * r - reference.r).norm(), 1e-2) << t;
    EXPECT_LT((back * (v + earth_rate.cross(r)) - reference.v).norm(), 1e-5) << t;
  }
  EXPECT_GT(track.steps(), 500u);   // ~80 s steps
  EXPECT_LT(track.steps(), 3000u);
  Eigen::Vector3d r, v;
  EXPECT_THROW(track.at(10.0, r, v), std::logic_error);
}

}  // namespace
}  // namespace orbitlab::orbit
