#pragma once
// The `attitude` job kind: seed 000's gyrostat under one of its laws, on the full model (orbit
// with 16x16 gravity and drag + attitude) or the simplified one. Inputs in degrees at this edge.

#include <optional>
#include <vector>

#include "engine/scenario/orbit_scenario.h"
#include "engine/attitude/control_law.h"
#include "engine/scenario/run.h"

namespace orbitlab::scenario {

struct AttitudeScenarioInput {
  enum class Model { kFull, kSimplified };
  using Law = attitude::ControlLaw;  // the engine's one enum of S0's laws
  Model model = Model::kFull;
  std::optional<OrbitScenarioInput> orbit;  // required for the full model
  Law law = Law::kPassive;
  std::vector<double> k_omega, k_h, k_a;   // empty = the paper's
  std::optional<double> xi;
  std::vector<double> a0_angles_deg;
  std::vector<double> initial_angles_deg;
  std::vector<double> initial_rates_deg_s;
  std::vector<double> initial_wheel_momentum_n_m_s;
  std::optional<double> max_wheel_momentum_n_m_s;
  std::optional<double> max_wheel_torque_n_m;
  std::vector<double> inertia_kg_m2;
  std::optional<double> step_s;
  std::optional<double> orbit_rate_rad_s;
};

inline constexpr double kDefaultAttitudeStep_s = 2.0;

std::vector<FieldError> validate_attitude_scenario(const AttitudeScenarioInput& input,
                                                   const JobTiming& timing, const JobLimits& limits);
std::vector<ColumnInfo> attitude_columns(AttitudeScenarioInput::Model model);
RunOutcome run_attitude_scenario(const AttitudeScenarioInput& input, const JobTiming& timing,
                                 SampleSink& sink, RunControl& control);

}  // namespace orbitlab::scenario
