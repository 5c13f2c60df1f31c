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
  k.thrust_model = c.thrust_model() == Pb::THRUST_MODEL_ON_OFF           ? relative::ThrustModel::kOnOff
                   : c.thrust_model() == Pb::THRUST_MODEL_ON_OFF_NEAREST ? relative::ThrustModel::kOnOffNearest
                                                                         : relative::ThrustModel::kThrottled;
  k.single_channel_gain = c.single_channel_gain() == Pb::SINGLE_CHANNEL_GAIN_TWO_CHANNEL
                              ? relative::SingleChannelGain::kTwoChannelDropped
                              : relative::SingleChannelGain::kOwnRiccati;
  if (c.has_riccati_rel_tolerance()) k.riccati_rel_tolerance = c.riccati_rel_tolerance();
  if (c.has_flight_rel_tolerance()) k.flight_rel_tolerance = c.flight_rel_tolerance();
  if (c.has_navigation_runs()) k.navigation_runs = bounded_count(c.navigation_runs(), 100000000u);
  if (c.has_sigma_position_m()) k.sigma_position_m = c.sigma_position_m();
  if (c.has_sigma_velocity_m_s()) k.sigma_velocity_m_s = c.sigma_velocity_m_s();
  using Errors = scenario::InspectionScenarioInput::Control::NavigationErrors;
  k.navigation_errors = c.navigation_errors() == Pb::NAVIGATION_ERRORS_START_ONLY       ? Errors::kStartOnly
                        : c.navigation_errors() == Pb::NAVIGATION_ERRORS_ESTIMATES_ONLY ? Errors::kEstimatesOnly
                                                                                        : Errors::kStartAndEstimates;
  k.nominal_from_design = c.nominal_from_design();
  k.predict_from_estimate = c.predict_from_estimate();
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
  out.hill_drift_free = m.hill_drift_free();
  out.nominal_target_state = m.nominal_target_state();
  if (m.has_runs()) out.runs = bounded_count(m.runs(), 100000000u);
  if (m.has_sigma_position_m()) out.sigma_position_m = m.sigma_position_m();
  if (m.has_sigma_velocity_m_s()) out.sigma_velocity_m_s = m.sigma_velocity_m_s();
  if (m.has_sigma_theta0_deg()) out.sigma_theta0_deg = m.sigma_theta0_deg();
  if (m.has_sigma_impulse_m_s()) out.sigma_impulse_m_s = m.sigma_impulse_m_s();
  return out;
}

using In = scenario::InspectionScenarioInput;
using Pb = v1::InspectionScenario;

In::Target target_input(const Pb::Target& t) {
  In::Target out;
  out.perigee_altitude_km = t.perigee_altitude_km();
  out.eccentricity = t.eccentricity();
  out.inclination_deg = t.inclination_deg();
  out.raan_deg = t.raan_deg();
  out.arg_perigee_deg = t.arg_perigee_deg();
  out.arg_latitude_deg = t.arg_latitude_deg();
  if (t.has_critical_argument()) out.critical_argument = bounded_count(t.critical_argument(), 1000u);
  return out;
}

In::Start start_input(const Pb::Start& s) {
  In::Start out;
  out.position_m = list(s.position_m());
  out.velocity = s.velocity() == Pb::Start::VELOCITY_HILL    ? In::Start::Velocity::kHill
                 : s.velocity() == Pb::Start::VELOCITY_GIVEN ? In::Start::Velocity::kGiven
                                                             : In::Start::Velocity::kEnergyMatched;
  out.velocity_m_s = list(s.velocity_m_s());
  out.z_velocity_m_s = s.z_velocity_m_s();
  return out;
}

In::Flight flight_input(const Pb::Flight& f) {
  In::Flight out;
  out.j2 = f.has_j2() ? f.j2() : true;
  out.moon = f.moon();
  out.epoch_utc = f.epoch_utc();
  if (f.has_step_s()) out.step_s = f.step_s();
  if (f.has_threshold()) out.threshold = f.threshold();
  out.deformation = f.deformation() == Pb::Flight::DEFORMATION_CENTRE_DRIFT      ? In::Flight::Deformation::kCentreDrift
                    : f.deformation() == Pb::Flight::DEFORMATION_REVOLUTION_SIZE ? In::Flight::Deformation::kRevolutionSize
                                                                                 : In::Flight::Deformation::kAuto;
  out.integrator = f.integrator() == Pb::Flight::INTEGRATOR_RKF78    ? In::Flight::Integrator::kRkf78
                   : f.integrator() == Pb::Flight::INTEGRATOR_ADAMS8 ? In::Flight::Integrator::kAdams8
                                                                     : In::Flight::Integrator::kRk4;
  if (f.has_rel_tolerance()) out.rel_tolerance = f.rel_tolerance();
  if (f.has_monitor_interval_s()) out.monitor_interval_s = f.monitor_interval_s();
  return out;
}

// A scan's range: the engine's defaults where the proto leaves a field unset.
template <class Scan, class Message>
Scan scan_input(const Message& m) {
  Scan out;
  out.start_deg = m.start_deg();
  if (m.has_step_deg()) out.step_deg = m.step_deg();
  if (m.has_end_deg()) out.end_deg = m.end_deg();
  return out;
}

In::MonteCarlo monte_carlo_input(const Pb::MonteCarlo& m) {
  In::MonteCarlo out;
  for (const auto& c : m.cycles()) {
    In::MonteCarlo::Cycle cycle;
    cycle.label = c.label();
    cycle.sigma_position_m = list(c.sigma_position_m());
    cycle.sigma_velocity_m_s = list(c.sigma_velocity_m_s());
    cycle.r_position_position = c.r_position_position();
    cycle.r_position_velocity = c.r_position_velocity();
    cycle.sigma_theta0_deg = c.sigma_theta0_deg();
    out.cycles.push_back(cycle);
  }
  if (m.has_runs()) out.runs = bounded_count(m.runs(), 100000000u);
  out.first_run = bounded_count(m.first_run(), 1000000000u);
  out.run_to_cap = m.run_to_cap();
  return out;
}

// Each case resolved: the campaign's settings with the case's set fields over them (no cases:
// one unnamed case of the campaign's settings).
In::ContinuousControl control_campaign_input(const Pb::ControlCampaign& m) {
  In::ContinuousControl out;
  for (const auto& c : m.cases()) {
    Pb::ContinuousControl merged = m.control();
    merged.MergeFrom(c.control());
    In::ControlCase resolved;
    resolved.label = c.label();
    resolved.control = control_input(merged);
    if (c.has_perigee_altitude_km()) resolved.perigee_altitude_km = c.perigee_altitude_km();
    if (c.has_x0_m()) resolved.x0_m = c.x0_m();
    out.cases.push_back(resolved);
  }
  if (m.cases().empty()) out.cases.push_back({"", control_input(m.control()), {}, {}});
  return out;
}

In::ImpulseMaintenance maintenance_campaign_input(const Pb::MaintenanceCampaign& m) {
  In::ImpulseMaintenance out;
  for (const auto& c : m.cases()) {
    Pb::Maintenance merged = m.maintenance();
    merged.MergeFrom(c.maintenance());
    In::MaintenanceCase resolved;
    resolved.label = c.label();
    resolved.maintenance = maintenance_input(merged);
    if (c.has_critical_argument()) resolved.critical_argument = bounded_count(c.critical_argument(), 1000u);
    resolved.arg_latitude_offset_deg = c.arg_latitude_offset_deg();
    resolved.along_track_velocity_offset_m_s = c.along_track_velocity_offset_m_s();
    out.cases.push_back(resolved);
  }
  if (m.cases().empty()) out.cases.push_back({"", maintenance_input(m.maintenance()), {}, 0, 0});
  return out;
}

In::Mode mode_input(const Pb& a) {
  switch (a.mode_case()) {
    case Pb::kDesign: return In::Design{};
    case Pb::kThetaScan: {
      auto scan = scan_input<In::ThetaScan>(a.theta_scan());
      scan.with_and_without_moon = a.theta_scan().with_and_without_moon();
      return scan;
    }
    case Pb::kDesignTable:
      return In::DesignTable{list(a.design_table().x0_m()), list(a.design_table().perigee_altitudes_km()),
                             list(a.design_table().eccentricities())};
    case Pb::kMonteCarlo: return monte_carlo_input(a.monte_carlo());
    case Pb::kErrorSweep: {
      const auto& e = a.error_sweep();
      using Q = In::ErrorSweep::Quantity;
      return In::ErrorSweep{e.quantity() == Pb::ErrorSweep::QUANTITY_Y_DOT0   ? Q::kYDot0
                            : e.quantity() == Pb::ErrorSweep::QUANTITY_THETA0 ? Q::kTheta0
                                                                              : Q::kX0,
                            list(e.errors())};
    }
    case Pb::kPerturbationSweep: {
      const auto& p = a.perturbation_sweep();
      return In::PerturbationSweep{list(p.altitudes_km()), list(p.x0_m()), list(p.ballistic_differences_m2_kg()),
                                   list(p.drag_density_kg_m3())};
    }
    case Pb::kDesignFamily: {
      const auto& f = a.design_family();
      return In::DesignFamily{list(f.positions_m()), list(f.eccentricities()), list(f.arg_latitudes_deg())};
    }
    case Pb::kSizeScan: {
      auto scan = scan_input<In::SizeScan>(a.size_scan());
      scan.positions_m = list(a.size_scan().positions_m());
      return scan;
    }
    case Pb::kContinuousControl: return control_campaign_input(a.continuous_control());
    case Pb::kImpulseMaintenance: return maintenance_campaign_input(a.impulse_maintenance());
    case Pb::kPassive:
    case Pb::MODE_NOT_SET: break;
  }
  return In::Passive{};
}

In inspection_input(const Pb& a, std::uint64_t seed) {
  In in;
  in.target = target_input(a.target());
  in.start = start_input(a.start());
  in.flight = flight_input(a.flight());
  in.mode = mode_input(a);
  in.seed = seed;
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
          [](const v1::JobSpec&) { return std::vector<std::string>{}; },
          [](const v1::JobSpec& spec) {
            return scenario::plan_inspection_units(inspection_input(spec.inspection(), spec.seed()),
                                                   {spec.duration_s(), spec.sample_interval_s()});
          },
          // The flight's epoch places the Moon (1.3); a result indexed by time counts from it.
          [](const v1::JobSpec& spec) {
            const std::string& epoch = spec.inspection().flight().epoch_utc();
            return epoch.empty() ? std::string(scenario::kS1MoonEpochUtc) : epoch;
          }};
}

}  // namespace orbitlab::server::kinds
