// The `inspection` job kind: seed 001's inspector about a target, every mode
// (engine/scenario/inspection_scenario.h).
#include "engine/scenario/inspection_scenario.h"
#include "server/jobs/job_kinds.h"
#include "server/jobs/kinds/proto_fields.h"

namespace orbitlab::server::kinds {

namespace {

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
  if (c.has_resolve_count()) k.resolve_count = bounded_count(c.resolve_count(), 100000000u);
  if (c.has_resolve_interval_s()) k.resolve_interval_s = c.resolve_interval_s();
  if (c.has_step_s()) k.step_s = c.step_s();
  if (c.has_ballistic_difference_m2_kg()) k.ballistic_difference_m2_kg = c.ballistic_difference_m2_kg();
  if (c.has_density_kg_m3()) k.density_kg_m3 = c.density_kg_m3();
  k.thruster = c.thruster();
  if (c.has_max_accel_m_s2()) k.max_accel_m_s2 = c.max_accel_m_s2();
  k.nadir_only = c.nadir_only();
  k.uncontrolled = c.uncontrolled();
  k.continuous_feedback = c.continuous_feedback();
  if (c.has_navigation_runs()) k.navigation_runs = bounded_count(c.navigation_runs(), 100000000u);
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
  if (m.has_point()) out.point = bounded_count(m.point(), 1000u);
  if (m.has_max_impulses()) out.max_impulses = bounded_count(m.max_impulses(), 100000000u);
  if (m.has_budget_m_s()) out.budget_m_s = m.budget_m_s();
  if (m.has_fixed_magnitude_m_s()) out.fixed_magnitude_m_s = m.fixed_magnitude_m_s();
  out.keep_out_m = m.keep_out_m();
  if (m.has_max_passive_s()) out.max_passive_s = m.max_passive_s();
  out.region_trigger = m.region_trigger();
  out.match_field_energy = m.match_field_energy();
  if (m.has_runs()) out.runs = bounded_count(m.runs(), 100000000u);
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
  if (t.has_critical_argument()) in.critical_argument = bounded_count(t.critical_argument(), 1000u);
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
  if (a.has_scan_step_deg()) in.scan_step_deg = a.scan_step_deg();
  if (a.has_scan_end_deg()) in.scan_end_deg = a.scan_end_deg();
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
  if (a.has_runs()) in.runs = bounded_count(a.runs(), 100000000u);
  in.first_run = bounded_count(a.first_run(), 1000000000u);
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
    if (c.has_critical_argument()) resolved.critical_argument = bounded_count(c.critical_argument(), 1000u);
    resolved.arg_latitude_offset_deg = c.arg_latitude_offset_deg();
    resolved.along_track_velocity_offset_m_s = c.along_track_velocity_offset_m_s();
    in.maintenance_cases.push_back(resolved);
  }
  if (a.maintenance_cases().empty() && in.mode == In::Mode::kImpulseMaintenance) {
    in.maintenance_cases.push_back({"", maintenance_input(a.maintenance()), {}, 0, 0});
  }
  return in;
}

}  // namespace

JobKind inspection() {
  return {"inspection", v1::JobSpec::kInspection,
          [](const v1::JobSpec& spec, const scenario::JobLimits& limits) {
            return scenario::validate_inspection_scenario(inspection_input(spec.inspection(), spec.seed()),
                                                          {spec.duration_s(), spec.sample_interval_s()}, limits);
          },
          [](const v1::JobSpec& spec, scenario::SampleSink& sink, scenario::RunControl& control) {
            return scenario::run_inspection_scenario(inspection_input(spec.inspection(), spec.seed()),
                                                     {spec.duration_s(), spec.sample_interval_s()}, sink, control);
          },
          [](const v1::JobSpec&) { return std::vector<std::string>{}; }};
}

}  // namespace orbitlab::server::kinds
