// The `orbit` job kind: one spacecraft's centre of mass (engine/scenario/orbit_scenario.h).
#include "server/jobs/kinds/orbit_kind.h"

#include "server/jobs/job_kinds.h"
#include "server/jobs/kinds/proto_fields.h"

namespace orbitlab::server::kinds {

scenario::OrbitScenarioInput orbit_input(const v1::OrbitScenario& o) {
  scenario::OrbitScenarioInput in;
  in.perigee_altitude_km = optional_field(o.has_perigee_altitude_km(), o.perigee_altitude_km());
  in.apogee_altitude_km = optional_field(o.has_apogee_altitude_km(), o.apogee_altitude_km());
  in.semi_major_axis_km = optional_field(o.has_semi_major_axis_km(), o.semi_major_axis_km());
  in.eccentricity = optional_field(o.has_eccentricity(), o.eccentricity());
  in.inclination_deg = o.inclination_deg();
  in.raan_deg = o.raan_deg();
  in.arg_perigee_deg = o.arg_perigee_deg();
  in.initial_arg_latitude_deg = o.initial_arg_latitude_deg();
  switch (o.gravity()) {
    case v1::OrbitScenario::GRAVITY_POINT_MASS:
      in.gravity = scenario::OrbitGravity::kPointMass;
      break;
    case v1::OrbitScenario::GRAVITY_SPHERICAL_HARMONICS:
      in.gravity = scenario::OrbitGravity::kSphericalHarmonics;
      break;
    default:
      in.gravity = scenario::OrbitGravity::kJ2;
  }
  if (o.has_gravity_degree()) in.gravity_degree = bounded_count(o.gravity_degree(), 100000u);
  if (o.has_gravity_order()) in.gravity_order = bounded_count(o.gravity_order(), 100000u);
  in.step_s = optional_field(o.has_step_s(), o.step_s());
  in.epoch_utc = o.epoch_utc();
  if (o.has_drag()) {
    const auto& d = o.drag();
    scenario::DragInput drag;
    switch (d.atmosphere()) {
      case v1::OrbitScenario::Drag::ATMOSPHERE_EXPONENTIAL:
        drag.atmosphere = environment::AtmosphereKind::kExponential;
        break;
      case v1::OrbitScenario::Drag::ATMOSPHERE_NRLMSISE00:
        drag.atmosphere = environment::AtmosphereKind::kNrlmsise00;
        break;
      default:
        drag.atmosphere = environment::AtmosphereKind::kGost2004;
    }
    drag.cd_area_over_mass_m2_kg = d.cd_area_over_mass_m2_kg();
    if (d.has_f10_7_sfu()) drag.f10_7_sfu = d.f10_7_sfu();
    if (d.has_f81_sfu()) drag.f81_sfu = d.f81_sfu();
    if (d.has_ap()) drag.ap = d.ap();
    drag.ap_history.assign(d.ap_history().begin(), d.ap_history().end());
    in.drag = drag;
  }
  in.sun_gravity = o.sun_gravity();
  in.moon_gravity = o.moon_gravity();
  in.moon_two_body_s1 = o.moon_ephemeris() == v1::OrbitScenario::MOON_EPHEMERIS_S1_TWO_BODY;
  in.adaptive = o.integrator() == v1::OrbitScenario::INTEGRATOR_RKF78;
  if (o.has_rel_tolerance()) in.rel_tolerance = o.rel_tolerance();
  in.formulation = o.formulation() == v1::OrbitScenario::FORMULATION_GREENWICH
                       ? orbit::Formulation::kGreenwich
                       : orbit::Formulation::kInertial;
  return in;
}

JobKind orbit() {
  return {"orbit", v1::JobSpec::kOrbit,
          [](const v1::JobSpec& spec, const scenario::JobLimits& limits) {
            // Enum values the proto does not name are refused before (validate_spec).
            return scenario::validate_orbit_scenario(orbit_input(spec.orbit()), {spec.duration_s(), spec.sample_interval_s()},
                                                     limits);
          },
          [](const v1::JobSpec& spec, scenario::SampleSink& sink, scenario::RunControl& control) {
            return scenario::run_orbit_scenario(orbit_input(spec.orbit()), {spec.duration_s(), spec.sample_interval_s()},
                                                sink, control);
          },
          [](const v1::JobSpec&) { return std::vector<std::string>{"oem", "czml"}; },
          nullptr,
          [](const v1::JobSpec& spec) {
            return spec.orbit().epoch_utc().empty() ? std::string(scenario::kDefaultEpochUtc) : spec.orbit().epoch_utc();
          }};
}

}  // namespace orbitlab::server::kinds
