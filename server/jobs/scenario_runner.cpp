#include "server/jobs/scenario_runner.h"

#include <algorithm>
#include <stdexcept>

#include "engine/scenario/attitude_analysis.h"
#include "engine/scenario/attitude_scenario.h"
#include "engine/scenario/inspection_scenario.h"
#include "engine/scenario/orbit_scenario.h"

namespace orbitlab::server {

namespace {

constexpr std::size_t kMaxNameLength = 200;
constexpr std::size_t kMaxDescriptionLength = 4000;

template <class T>
std::optional<double> optional_field(bool present, T value) {
  return present ? std::optional<double>(value) : std::nullopt;
}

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
  if (o.has_gravity_degree()) in.gravity_degree = static_cast<int>(std::min(o.gravity_degree(), 100000u));
  if (o.has_gravity_order()) in.gravity_order = static_cast<int>(std::min(o.gravity_order(), 100000u));
  in.step_s = optional_field(o.has_step_s(), o.step_s());
  in.epoch_utc = o.epoch_utc();
  if (o.has_drag()) {
    const auto& d = o.drag();
    scenario::DragInput drag;
    drag.atmosphere = d.atmosphere() == v1::OrbitScenario::Drag::ATMOSPHERE_EXPONENTIAL
                          ? environment::AtmosphereKind::kExponential
                          : environment::AtmosphereKind::kGost2004;
    drag.cd_area_over_mass_m2_kg = d.cd_area_over_mass_m2_kg();
    if (d.has_f10_7_sfu()) drag.f10_7_sfu = d.f10_7_sfu();
    if (d.has_f81_sfu()) drag.f81_sfu = d.f81_sfu();
    if (d.has_ap()) drag.ap = d.ap();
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

scenario::AttitudeAnalysisInput attitude_analysis_input(const v1::AttitudeAnalysisScenario& a) {
  scenario::AttitudeAnalysisInput in;
  in.law = a.law() == v1::AttitudeAnalysisScenario::LAW_17   ? scenario::AttitudeAnalysisInput::Law::kLaw17
           : a.law() == v1::AttitudeAnalysisScenario::LAW_19 ? scenario::AttitudeAnalysisInput::Law::kLaw19
                                                               : scenario::AttitudeAnalysisInput::Law::kUnspecified;
  in.inertia_kg_m2.assign(a.inertia_kg_m2().begin(), a.inertia_kg_m2().end());
  if (a.has_orbit_rate_rad_s()) in.orbit_rate_rad_s = a.orbit_rate_rad_s();
  in.k_omega.assign(a.k_omega().begin(), a.k_omega().end());
  in.k_h.assign(a.k_h().begin(), a.k_h().end());
  in.k_a.assign(a.k_a().begin(), a.k_a().end());
  if (a.has_alpha()) in.alpha = a.alpha();
  in.keep_given_gains = a.keep_given_gains();
  switch (a.analysis()) {
    case v1::AttitudeAnalysisScenario::ANALYSIS_PASSIVE_SEARCH:
      in.analysis = scenario::AttitudeAnalysisInput::Analysis::kPassiveSearch;
      break;
    case v1::AttitudeAnalysisScenario::ANALYSIS_A0_AVERAGING:
      in.analysis = scenario::AttitudeAnalysisInput::Analysis::kA0Averaging;
      break;
    default:
      in.analysis = scenario::AttitudeAnalysisInput::Analysis::kLinearisation;
  }
  if (a.has_orbit()) in.orbit = orbit_input(a.orbit());
  in.initial_angles_deg.assign(a.initial_angles_deg().begin(), a.initial_angles_deg().end());
  in.initial_rates_deg_s.assign(a.initial_rates_deg_s().begin(), a.initial_rates_deg_s().end());
  if (a.has_averaging_span_s()) in.averaging_span_s = a.averaging_span_s();
  return in;
}

std::vector<double> list(const google::protobuf::RepeatedField<double>& field) {
  return std::vector<double>(field.begin(), field.end());
}

scenario::AttitudeScenarioInput attitude_input(const v1::AttitudeScenario& a) {
  using In = scenario::AttitudeScenarioInput;
  In in;
  in.model = a.model() == v1::AttitudeScenario::MODEL_SIMPLIFIED ? In::Model::kSimplified : In::Model::kFull;
  if (a.has_orbit()) in.orbit = orbit_input(a.orbit());
  switch (a.law()) {
    case v1::AttitudeScenario::LAW_11: in.law = In::Law::kLaw11; break;
    case v1::AttitudeScenario::LAW_15: in.law = In::Law::kLaw15; break;
    case v1::AttitudeScenario::LAW_17: in.law = In::Law::kLaw17; break;
    case v1::AttitudeScenario::LAW_19: in.law = In::Law::kLaw19; break;
    default: in.law = In::Law::kPassive;
  }
  in.k_omega = list(a.k_omega());
  in.k_h = list(a.k_h());
  in.k_a = list(a.k_a());
  if (a.has_xi()) in.xi = a.xi();
  in.a0_angles_deg = list(a.a0_angles_deg());
  in.initial_angles_deg = list(a.initial_angles_deg());
  in.initial_rates_deg_s = list(a.initial_rates_deg_s());
  in.initial_wheel_momentum_n_m_s = list(a.initial_wheel_momentum_n_m_s());
  if (a.has_max_wheel_momentum_n_m_s()) in.max_wheel_momentum_n_m_s = a.max_wheel_momentum_n_m_s();
  if (a.has_max_wheel_torque_n_m()) in.max_wheel_torque_n_m = a.max_wheel_torque_n_m();
  in.inertia_kg_m2 = list(a.inertia_kg_m2());
  if (a.has_step_s()) in.step_s = a.step_s();
  if (a.has_orbit_rate_rad_s()) in.orbit_rate_rad_s = a.orbit_rate_rad_s();
  return in;
}

// The job's control with a case's set fields over it (proto3 `optional` presence: MergeFrom
// copies exactly the fields a case sets).
scenario::InspectionScenarioInput::Control control_input(const v1::InspectionScenario::ContinuousControl& c) {
  using Pb = v1::InspectionScenario::ContinuousControl;
  scenario::InspectionScenarioInput::Control k;
  k.law = c.law() == Pb::LAW_SDRE ? relative::ControlLaw::kSdre : relative::ControlLaw::kLqr;
  k.channels = c.channels() == Pb::CHANNELS_X_ONLY   ? relative::ControlChannels::kXOnly
               : c.channels() == Pb::CHANNELS_Y_ONLY ? relative::ControlChannels::kYOnly
                                                     : relative::ControlChannels::kBoth;
  if (c.has_terminal_weight()) k.terminal_weight = c.terminal_weight();
  if (c.has_velocity_weight()) k.velocity_weight = c.velocity_weight();
  if (c.has_horizon_s()) k.horizon_s = c.horizon_s();
  if (c.has_resolve_count()) k.resolve_count = static_cast<int>(std::min(c.resolve_count(), 100000000u));
  if (c.has_resolve_interval_s()) k.resolve_interval_s = c.resolve_interval_s();
  if (c.has_step_s()) k.step_s = c.step_s();
  if (c.has_ballistic_difference_m2_kg()) k.ballistic_difference_m2_kg = c.ballistic_difference_m2_kg();
  if (c.has_density_kg_m3()) k.density_kg_m3 = c.density_kg_m3();
  k.thruster = c.thruster();
  if (c.has_max_accel_m_s2()) k.max_accel_m_s2 = c.max_accel_m_s2();
  k.nadir_only = c.nadir_only();
  k.uncontrolled = c.uncontrolled();
  k.continuous_feedback = c.continuous_feedback();
  if (c.has_navigation_runs()) k.navigation_runs = static_cast<int>(std::min(c.navigation_runs(), 100000000u));
  if (c.has_sigma_position_m()) k.sigma_position_m = c.sigma_position_m();
  if (c.has_sigma_velocity_m_s()) k.sigma_velocity_m_s = c.sigma_velocity_m_s();
  return k;
}

scenario::InspectionScenarioInput::Maintenance maintenance_input(const v1::InspectionScenario::Maintenance& m) {
  scenario::InspectionScenarioInput::Maintenance out;
  using Pb = v1::InspectionScenario::Maintenance;
  out.points = m.points() == Pb::POINTS_NOMINAL_CROSSINGS ? relative::CorrectionPoints::kNominalCrossings
               : m.points() == Pb::POINTS_LOCAL_VERTICAL  ? relative::CorrectionPoints::kLocalVertical
                                                          : relative::CorrectionPoints::kCriticalArguments;
  if (m.has_point()) out.point = static_cast<int>(std::min(m.point(), 1000u));
  if (m.has_max_impulses()) out.max_impulses = static_cast<int>(std::min(m.max_impulses(), 100000000u));
  if (m.has_budget_m_s()) out.budget_m_s = m.budget_m_s();
  if (m.has_fixed_magnitude_m_s()) out.fixed_magnitude_m_s = m.fixed_magnitude_m_s();
  out.keep_out_m = m.keep_out_m();
  if (m.has_max_passive_s()) out.max_passive_s = m.max_passive_s();
  out.region_trigger = m.region_trigger();
  out.match_field_energy = m.match_field_energy();
  if (m.has_runs()) out.runs = static_cast<int>(std::min(m.runs(), 100000000u));
  if (m.has_sigma_position_m()) out.sigma_position_m = m.sigma_position_m();
  if (m.has_sigma_velocity_m_s()) out.sigma_velocity_m_s = m.sigma_velocity_m_s();
  if (m.has_sigma_theta0_deg()) out.sigma_theta0_deg = m.sigma_theta0_deg();
  if (m.has_sigma_impulse_m_s()) out.sigma_impulse_m_s = m.sigma_impulse_m_s();
  return out;
}

scenario::InspectionScenarioInput inspection_input(const v1::InspectionScenario& a, std::uint64_t seed) {
  using In = scenario::InspectionScenarioInput;
  In in;
  in.seed = seed;
  switch (a.mode()) {
    case v1::InspectionScenario::MODE_DESIGN: in.mode = In::Mode::kDesign; break;
    case v1::InspectionScenario::MODE_THETA_SCAN: in.mode = In::Mode::kThetaScan; break;
    case v1::InspectionScenario::MODE_DESIGN_TABLE: in.mode = In::Mode::kDesignTable; break;
    case v1::InspectionScenario::MODE_MONTE_CARLO: in.mode = In::Mode::kMonteCarlo; break;
    case v1::InspectionScenario::MODE_ERROR_SWEEP: in.mode = In::Mode::kErrorSweep; break;
    case v1::InspectionScenario::MODE_PERTURBATION_SWEEP: in.mode = In::Mode::kPerturbationSweep; break;
    case v1::InspectionScenario::MODE_DESIGN_FAMILY: in.mode = In::Mode::kDesignFamily; break;
    case v1::InspectionScenario::MODE_SIZE_SCAN: in.mode = In::Mode::kSizeScan; break;
    case v1::InspectionScenario::MODE_CONTINUOUS_CONTROL: in.mode = In::Mode::kContinuousControl; break;
    case v1::InspectionScenario::MODE_IMPULSE_MAINTENANCE: in.mode = In::Mode::kImpulseMaintenance; break;
    default: in.mode = In::Mode::kPassive;
  }
  const auto& t = a.target();
  in.perigee_altitude_km = t.perigee_altitude_km();
  in.eccentricity = t.eccentricity();
  in.inclination_deg = t.inclination_deg();
  in.raan_deg = t.raan_deg();
  in.arg_perigee_deg = t.arg_perigee_deg();
  in.arg_latitude_deg = t.arg_latitude_deg();
  if (t.has_critical_argument()) in.critical_argument = static_cast<int>(std::min(t.critical_argument(), 1000u));
  in.initial_position_m = list(a.initial_position_m());
  in.velocity = a.velocity() == v1::InspectionScenario::VELOCITY_HILL    ? In::Velocity::kHill
                : a.velocity() == v1::InspectionScenario::VELOCITY_GIVEN ? In::Velocity::kGiven
                                                                         : In::Velocity::kEnergyMatched;
  in.initial_velocity_m_s = list(a.initial_velocity_m_s());
  in.z_velocity_m_s = a.z_velocity_m_s();
  in.j2 = a.has_j2() ? a.j2() : true;
  in.moon = a.moon();
  in.epoch_utc = a.epoch_utc();
  if (a.has_step_s()) in.step_s = a.step_s();
  if (a.has_threshold()) in.threshold = a.threshold();
  in.deformation = a.deformation() == v1::InspectionScenario::DEFORMATION_CENTRE_DRIFT ? In::Deformation::kCentreDrift
                   : a.deformation() == v1::InspectionScenario::DEFORMATION_REVOLUTION_SIZE
                       ? In::Deformation::kRevolutionSize
                       : In::Deformation::kAuto;
  in.scan_start_deg = a.scan_start_deg();
  in.scan_step_deg = a.has_scan_step_deg() ? a.scan_step_deg() : 5.0;
  in.scan_end_deg = a.has_scan_end_deg() ? a.scan_end_deg() : 360.0 - in.scan_step_deg;
  in.scan_with_and_without_moon = a.scan_with_and_without_moon();
  in.table_x0_m = list(a.table_x0_m());
  in.table_perigee_altitudes_km = list(a.table_perigee_altitudes_km());
  in.table_eccentricities = list(a.table_eccentricities());
  for (const auto& c : a.cycles()) {
    In::Cycle cycle;
    cycle.label = c.label();
    cycle.sigma_position_m = list(c.sigma_position_m());
    cycle.sigma_velocity_m_s = list(c.sigma_velocity_m_s());
    cycle.r_position_position = c.r_position_position();
    cycle.r_position_velocity = c.r_position_velocity();
    cycle.sigma_theta0_deg = c.sigma_theta0_deg();
    in.cycles.push_back(cycle);
  }
  if (a.has_runs()) in.runs = static_cast<int>(std::min(a.runs(), 100000000u));
  in.first_run = static_cast<int>(std::min(a.first_run(), 1000000000u));
  in.run_to_cap = a.run_to_cap();
  in.sweep_quantity = a.sweep_quantity() == v1::InspectionScenario::SWEEP_Y_DOT0   ? In::SweepQuantity::kYDot0
                      : a.sweep_quantity() == v1::InspectionScenario::SWEEP_THETA0 ? In::SweepQuantity::kTheta0
                                                                                   : In::SweepQuantity::kX0;
  in.sweep_errors = list(a.sweep_errors());
  in.sweep_altitudes_km = list(a.sweep_altitudes_km());
  in.sweep_x0_m = list(a.sweep_x0_m());
  in.ballistic_differences_m2_kg = list(a.ballistic_differences_m2_kg());
  in.drag_density_kg_m3 = list(a.drag_density_kg_m3());
  in.positions_m = list(a.positions_m());
  in.family_eccentricities = list(a.family_eccentricities());
  in.family_arg_latitudes_deg = list(a.family_arg_latitudes_deg());
  for (const auto& c : a.control_cases()) {
    v1::InspectionScenario::ContinuousControl merged = a.control();
    merged.MergeFrom(c.control());
    In::ControlCase resolved;
    resolved.label = c.label();
    resolved.control = control_input(merged);
    if (c.has_perigee_altitude_km()) resolved.perigee_altitude_km = c.perigee_altitude_km();
    if (c.has_x0_m()) resolved.x0_m = c.x0_m();
    in.control_cases.push_back(resolved);
  }
  if (a.control_cases().empty() && in.mode == In::Mode::kContinuousControl) in.control_cases.push_back({"", control_input(a.control()), {}, {}});
  for (const auto& c : a.maintenance_cases()) {
    v1::InspectionScenario::Maintenance merged = a.maintenance();
    merged.MergeFrom(c.maintenance());
    In::MaintenanceCase resolved;
    resolved.label = c.label();
    resolved.maintenance = maintenance_input(merged);
    if (c.has_critical_argument()) resolved.critical_argument = static_cast<int>(std::min(c.critical_argument(), 1000u));
    resolved.arg_latitude_offset_deg = c.arg_latitude_offset_deg();
    resolved.along_track_velocity_offset_m_s = c.along_track_velocity_offset_m_s();
    in.maintenance_cases.push_back(resolved);
  }
  if (a.maintenance_cases().empty() && in.mode == In::Mode::kImpulseMaintenance) {
    in.maintenance_cases.push_back({"", maintenance_input(a.maintenance()), {}, 0, 0});
  }
  return in;
}

scenario::JobTiming timing_of(const v1::JobSpec& spec) {
  return {spec.duration_s(), spec.sample_interval_s()};
}

}  // namespace

std::string scenario_kind(const v1::JobSpec& spec) {
  switch (spec.scenario_case()) {
    case v1::JobSpec::kOrbit:
      return "orbit";
    case v1::JobSpec::kAttitudeAnalysis:
      return "attitude_analysis";
    case v1::JobSpec::kAttitude:
      return "attitude";
    case v1::JobSpec::kInspection:
      return "inspection";
    case v1::JobSpec::SCENARIO_NOT_SET:
      return "";
  }
  return "";
}

std::vector<scenario::FieldError> validate_spec(const v1::JobSpec& spec,
                                                const scenario::JobLimits& limits) {
  std::vector<scenario::FieldError> errors;
  if (spec.name().size() > kMaxNameLength) {
    errors.push_back({"name", "longer than " + std::to_string(kMaxNameLength) + " characters"});
  }
  if (spec.description().size() > kMaxDescriptionLength) {
    errors.push_back(
        {"description", "longer than " + std::to_string(kMaxDescriptionLength) + " characters"});
  }
  if (spec.orbit().gravity() != v1::OrbitScenario::GRAVITY_UNSPECIFIED &&
      !v1::OrbitScenario::Gravity_IsValid(spec.orbit().gravity())) {
    errors.push_back({"orbit.gravity", "unknown gravity model"});
  }
  switch (spec.scenario_case()) {
    case v1::JobSpec::kOrbit: {
      auto more = scenario::validate_orbit_scenario(orbit_input(spec.orbit()), timing_of(spec),
                                                    limits);
      errors.insert(errors.end(), more.begin(), more.end());
      break;
    }
    case v1::JobSpec::kAttitudeAnalysis: {
      // An analysis has no simulated time: duration and sampling must stay unset.
      if (spec.duration_s() != 0 || spec.sample_interval_s() != 0) {
        errors.push_back({"duration_s", "an attitude_analysis job has no duration or sampling; leave "
                                        "duration_s and sample_interval_s unset"});
      }
      auto more = scenario::validate_attitude_analysis(attitude_analysis_input(spec.attitude_analysis()));
      errors.insert(errors.end(), more.begin(), more.end());
      break;
    }
    case v1::JobSpec::kAttitude: {
      auto more = scenario::validate_attitude_scenario(attitude_input(spec.attitude()), timing_of(spec), limits);
      errors.insert(errors.end(), more.begin(), more.end());
      break;
    }
    case v1::JobSpec::kInspection: {
      auto more = scenario::validate_inspection_scenario(inspection_input(spec.inspection(), spec.seed()), timing_of(spec), limits);
      errors.insert(errors.end(), more.begin(), more.end());
      break;
    }
    case v1::JobSpec::SCENARIO_NOT_SET:
      scenario::validate_timing(timing_of(spec), limits, errors);
      errors.push_back({"scenario", "required: set one scenario kind (orbit, attitude, attitude_analysis, inspection)"});
      break;
  }
  return errors;
}

scenario::RunOutcome run_spec(const v1::JobSpec& spec, scenario::SampleSink& sink,
                              scenario::RunControl& control) {
  switch (spec.scenario_case()) {
    case v1::JobSpec::kOrbit:
      return scenario::run_orbit_scenario(orbit_input(spec.orbit()), timing_of(spec), sink,
                                          control);
    case v1::JobSpec::kAttitudeAnalysis:
      return scenario::run_attitude_analysis(attitude_analysis_input(spec.attitude_analysis()),
                                             sink, control);
    case v1::JobSpec::kAttitude:
      return scenario::run_attitude_scenario(attitude_input(spec.attitude()), timing_of(spec), sink,
                                             control);
    case v1::JobSpec::kInspection:
      return scenario::run_inspection_scenario(inspection_input(spec.inspection(), spec.seed()), timing_of(spec), sink, control);
    case v1::JobSpec::SCENARIO_NOT_SET:
      break;
  }
  throw std::invalid_argument("job spec has no scenario");
}

std::string describe_errors(const std::vector<scenario::FieldError>& errors) {
  std::string text;
  for (const auto& e : errors) {
    if (!text.empty()) text += "; ";
    text += e.path + ": " + e.message;
  }
  return text;
}

}  // namespace orbitlab::server
