// The `attitude` job kind: seed 000's gyrostat in orbital orientation
// (engine/scenario/attitude_scenario.h).
#include "engine/scenario/attitude_scenario.h"
#include "engine/scenario/orbit_scenario.h"
#include "server/jobs/job_kinds.h"
#include "server/jobs/kinds/orbit_kind.h"
#include "server/jobs/kinds/proto_fields.h"

namespace orbitlab::server::kinds {

namespace {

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

}  // namespace

JobKind attitude() {
  return {"attitude", v1::JobSpec::kAttitude,
          [](const v1::JobSpec& spec, const scenario::JobLimits& limits) {
            return scenario::validate_attitude_scenario(attitude_input(spec.attitude()),
                                                        {spec.duration_s(), spec.sample_interval_s()}, limits);
          },
          [](const v1::JobSpec& spec, scenario::SampleSink& sink, scenario::RunControl& control) {
            return scenario::run_attitude_scenario(attitude_input(spec.attitude()),
                                                   {spec.duration_s(), spec.sample_interval_s()}, sink, control);
          },
          // The AEM and CZML need the inertial orbit, which only the full model (the default) has: decided
          // from the same mapping that chooses the model to run.
          [](const v1::JobSpec& spec) {
            return attitude_input(spec.attitude()).model == scenario::AttitudeScenarioInput::Model::kFull
                       ? std::vector<std::string>{"aem", "czml"}
                       : std::vector<std::string>{};
          },
          nullptr,
          // The simplified model's circular orbit has no calendar: its t is only time.
          [](const v1::JobSpec& spec) {
            if (attitude_input(spec.attitude()).model != scenario::AttitudeScenarioInput::Model::kFull) return std::string();
            const std::string& epoch = spec.attitude().orbit().epoch_utc();
            return epoch.empty() ? std::string(scenario::kDefaultEpochUtc) : epoch;
          }};
}

}  // namespace orbitlab::server::kinds
