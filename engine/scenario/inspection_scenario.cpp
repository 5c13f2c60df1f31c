#include "engine/scenario/inspection_scenario.h"

#include <cmath>
#include <stdexcept>

#include "engine/core/constants.h"
#include "engine/core/time.h"
#include "engine/scenario/inspection/modes.h"
#include "engine/scenario/validation.h"

namespace orbitlab::scenario {

namespace inspection {

void validate_flight_steps(const In& in, const JobTiming& timing, const JobLimits& limits, const char* what, Errors& errors) {
  const double step = in.step_s.value_or(kDefaultInspectionStep_s);
  if (std::isfinite(timing.duration_s) && timing.duration_s > 0 && timing.duration_s / step > limits.max_integration_steps) {
    errors.push_back({"inspection.step_s", what});
  }
}

}  // namespace inspection

namespace {

using namespace inspection;
using constants::kDegToRad;
using Eigen::Vector3d;

// What every mode reads: the target, the start, the integration settings.
void validate_target_and_start(const In& in, Errors& errors) {
  const auto finite = [](double v) { return std::isfinite(v); };
  // A design table and a perturbation sweep take their altitudes (and eccentricities) from lists.
  const bool table = in.mode == In::Mode::kDesignTable || in.mode == In::Mode::kPerturbationSweep;
  if (!table) {
    require_in(errors, "inspection.target.perigee_altitude_km", in.perigee_altitude_km, ranges::kPerigeeAltitude_km, "km");
    require_in(errors, "inspection.target.eccentricity", in.eccentricity, ranges::kEccentricity);
  }
  require_in(errors, "inspection.target.inclination_deg", in.inclination_deg, ranges::kInclination_deg, "deg");
  for (auto [value, path] : {std::pair{in.raan_deg, "inspection.target.raan_deg"},
                             std::pair{in.arg_perigee_deg, "inspection.target.arg_perigee_deg"},
                             std::pair{in.arg_latitude_deg, "inspection.target.arg_latitude_deg"}}) {
    if (!finite(value) || std::abs(value) > 720) errors.push_back({path, "must be a finite angle within +-720 deg"});
  }
  if (in.critical_argument) {
    if (*in.critical_argument < 1 || *in.critical_argument > 4) {
      errors.push_back({"inspection.target.critical_argument", "must be 1, 2, 3 or 4 (theta_0*_1..4 of (2.12))"});
    } else if (relative::critical_arguments_of_latitude(in.inclination_deg * kDegToRad).empty()) {
      errors.push_back({"inspection.target.critical_argument",
                        "(2.12) has no solution for this inclination (it needs 35.26 to 144.74 deg)"});
    }
  }
  if (!in.initial_position_m.empty()) {
    if (!finite3(in.initial_position_m)) {
      errors.push_back({"inspection.initial_position_m", "must list 3 finite values (x, y, z in m)"});
    } else if (Vector3d(in.initial_position_m[0], in.initial_position_m[1], in.initial_position_m[2]).norm() > 1e6) {
      errors.push_back({"inspection.initial_position_m", "must be within 1000 km of the target"});
    }
  }
  if (in.velocity == In::Velocity::kGiven && !finite3(in.initial_velocity_m_s)) {
    errors.push_back({"inspection.initial_velocity_m_s", "VELOCITY_GIVEN needs 3 finite values (m/s)"});
  }
  if (in.velocity != In::Velocity::kGiven && !in.initial_velocity_m_s.empty()) {
    errors.push_back({"inspection.initial_velocity_m_s", "applies to VELOCITY_GIVEN only"});
  }
  if (!finite(in.z_velocity_m_s) || std::abs(in.z_velocity_m_s) > 1000) {
    errors.push_back({"inspection.z_velocity_m_s", "must be within +-1000 m/s"});
  }
  if (!in.epoch_utc.empty()) {
    try {
      const auto date = time::parse_iso8601(in.epoch_utc);
      if (date.year < 1972 || date.year > 2199) errors.push_back({"inspection.epoch_utc", "must lie between 1972 and 2199"});
    } catch (const std::invalid_argument& e) {
      errors.push_back({"inspection.epoch_utc", e.what()});
    }
  }
  if (in.step_s && !(*in.step_s > 0 && *in.step_s <= 600)) errors.push_back({"inspection.step_s", "must be in (0, 600] s"});
  if (in.threshold && !(*in.threshold > 0 && *in.threshold < 1)) errors.push_back({"inspection.threshold", "must be in (0, 1)"});
}

// The one table from a mode to its module: a mode either runs as one stream of samples or plans
// independent units (units.h).
struct ModeEntry {
  In::Mode mode;
  void (*validate)(const In&, const JobTiming&, const JobLimits&, Errors&);
  RunOutcome (*run)(const In&, const JobTiming&, SampleSink&, RunControl&);
  std::unique_ptr<UnitPlan> (*plan)(const In&, const JobTiming&);
};

const ModeEntry& entry_of(In::Mode mode) {
  static const ModeEntry kModes[] = {
      {In::Mode::kDesign, validate_design, run_design, nullptr},
      {In::Mode::kPassive, validate_passive, run_passive, nullptr},
      {In::Mode::kThetaScan, validate_theta_scan, nullptr, plan_theta_scan},
      {In::Mode::kDesignTable, validate_design_table, nullptr, plan_design_table},
      {In::Mode::kMonteCarlo, validate_monte_carlo, nullptr, plan_monte_carlo},
      {In::Mode::kErrorSweep, validate_error_sweep, nullptr, plan_error_sweep},
      {In::Mode::kPerturbationSweep, validate_perturbation_sweep, nullptr, plan_perturbation_sweep},
      {In::Mode::kDesignFamily, validate_family_or_size_scan, run_design_family, nullptr},
      {In::Mode::kSizeScan, validate_family_or_size_scan, nullptr, plan_size_scan},
      {In::Mode::kContinuousControl, validate_continuous_control, nullptr, plan_continuous_control},
      {In::Mode::kImpulseMaintenance, validate_impulse_maintenance, nullptr, plan_impulse_maintenance},
  };
  for (const ModeEntry& e : kModes) {
    if (e.mode == mode) return e;
  }
  throw std::invalid_argument("unknown inspection mode");
}

void require_valid(const In& in, const JobTiming& timing) {
  if (!validate_inspection_scenario(in, timing, JobLimits::unbounded()).empty()) {
    throw std::invalid_argument("inspection scenario input is invalid");
  }
}

}  // namespace

std::vector<FieldError> validate_inspection_scenario(const In& in, const JobTiming& timing, const JobLimits& limits) {
  std::vector<FieldError> errors;
  validate_target_and_start(in, errors);
  entry_of(in.mode).validate(in, timing, limits, errors);
  return errors;
}

std::unique_ptr<UnitPlan> plan_inspection_units(const In& in, const JobTiming& timing) {
  require_valid(in, timing);
  const ModeEntry& e = entry_of(in.mode);
  return e.plan ? e.plan(in, timing) : nullptr;
}

RunOutcome run_inspection_scenario(const In& in, const JobTiming& timing, SampleSink& sink, RunControl& control) {
  require_valid(in, timing);
  const ModeEntry& e = entry_of(in.mode);
  if (e.run) return e.run(in, timing, sink, control);
  return run_units(*e.plan(in, timing), sink, control);
}

}  // namespace orbitlab::scenario
