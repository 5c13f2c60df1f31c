#include "engine/scenario/inspection_scenario.h"

#include <cmath>
#include <iterator>
#include <stdexcept>

#include "engine/core/constants.h"
#include "engine/scenario/inspection/modes.h"
#include "engine/scenario/validation.h"

namespace orbitlab::scenario {

namespace inspection {

void validate_flight_steps(const In& in, const JobTiming& timing, const JobLimits& limits, const char* what, Errors& errors) {
  const double step = flight_cost_step_s(in);
  if (std::isfinite(timing.duration_s) && timing.duration_s > 0 && timing.duration_s / step > limits.max_integration_steps) {
    errors.push_back({"inspection.flight.step_s", what});
  }
}

}  // namespace inspection

namespace {

using namespace inspection;
using constants::kDegToRad;
using Eigen::Vector3d;

constexpr Interval kFlightStep_s{0, 600, true, false};
constexpr Interval kThreshold{0, 1, true, true};  // (1.5)'s relative deformation
constexpr Interval kFlightRelTolerance{1e-14, 1e-8};
constexpr Interval kMonitorInterval_s{0, 600, true, false};
constexpr Interval kZVelocity_m_s{-1000, 1000};

// What every mode reads: the target, the start, the flight settings.
void validate_shared(const In& in, Errors& errors) {
  // A design table and a perturbation sweep take their altitudes (and eccentricities) from lists.
  const bool table = std::holds_alternative<In::DesignTable>(in.mode) || std::holds_alternative<In::PerturbationSweep>(in.mode);
  if (!table) {
    require_in(errors, "inspection.target.perigee_altitude_km", in.target.perigee_altitude_km, ranges::kPerigeeAltitude_km, "km");
    require_in(errors, "inspection.target.eccentricity", in.target.eccentricity, ranges::kEccentricity);
  }
  require_in(errors, "inspection.target.inclination_deg", in.target.inclination_deg, ranges::kInclination_deg, "deg");
  require_angle(errors, "inspection.target.raan_deg", in.target.raan_deg, 720);
  require_angle(errors, "inspection.target.arg_perigee_deg", in.target.arg_perigee_deg, 720);
  require_angle(errors, "inspection.target.arg_latitude_deg", in.target.arg_latitude_deg, 720);
  if (in.target.critical_argument) {
    if (*in.target.critical_argument < 1 || *in.target.critical_argument > 4) {
      errors.push_back({"inspection.target.critical_argument", "must be 1, 2, 3 or 4 (theta_0*_1..4 of (2.12))"});
    } else if (relative::critical_arguments_of_latitude(in.target.inclination_deg * kDegToRad).empty()) {
      errors.push_back({"inspection.target.critical_argument",
                        "(2.12) has no solution for this inclination (it needs 35.26 to 144.74 deg)"});
    }
  }
  if (!in.start.position_m.empty()) {
    if (!finite3(in.start.position_m)) {
      errors.push_back({"inspection.start.position_m", "must list 3 finite values (x, y, z in m)"});
    } else if (Vector3d(in.start.position_m[0], in.start.position_m[1], in.start.position_m[2]).norm() > 1e6) {
      errors.push_back({"inspection.start.position_m", "must be within 1000 km of the target"});
    }
  }
  if (in.start.velocity == In::Start::Velocity::kGiven && !finite3(in.start.velocity_m_s)) {
    errors.push_back({"inspection.start.velocity_m_s", "VELOCITY_GIVEN needs 3 finite values (m/s)"});
  }
  if (in.start.velocity != In::Start::Velocity::kGiven && !in.start.velocity_m_s.empty()) {
    errors.push_back({"inspection.start.velocity_m_s", "applies to VELOCITY_GIVEN only"});
  }
  require_in(errors, "inspection.start.z_velocity_m_s", in.start.z_velocity_m_s, kZVelocity_m_s, "m/s");
  require_epoch_utc(errors, "inspection.flight.epoch_utc", in.flight.epoch_utc);
  require_in(errors, "inspection.flight.step_s", in.flight.step_s, kFlightStep_s, "s");
  require_in(errors, "inspection.flight.threshold", in.flight.threshold, kThreshold);
  if (in.flight.integrator != In::Flight::Integrator::kRk4) {
    // Passive flights and their corrections have the dense-output paths; the other modes step
    // (1.1)/(1.2)/(1.3) with thrust or design loops of their own.
    const bool passive_flights = std::holds_alternative<In::Passive>(in.mode) || std::holds_alternative<In::ThetaScan>(in.mode) ||
                                 std::holds_alternative<In::MonteCarlo>(in.mode) || std::holds_alternative<In::ErrorSweep>(in.mode) ||
                                 std::holds_alternative<In::PerturbationSweep>(in.mode) ||
                                 std::holds_alternative<In::ImpulseMaintenance>(in.mode);
    if (!passive_flights) {
      errors.push_back({"inspection.flight.integrator",
                        "INTEGRATOR_RKF78 and INTEGRATOR_ADAMS8 apply to passive flights (passive, theta_scan, monte_carlo, "
                        "error_sweep, perturbation_sweep, impulse_maintenance); this mode steps with RK4 at step_s"});
    }
    require_in(errors, "inspection.flight.monitor_interval_s", in.flight.monitor_interval_s, kMonitorInterval_s, "s");
  } else if (in.flight.monitor_interval_s) {
    errors.push_back({"inspection.flight.monitor_interval_s", "applies only with INTEGRATOR_RKF78 or INTEGRATOR_ADAMS8"});
  }
  if (in.flight.integrator == In::Flight::Integrator::kRkf78) {
    require_in(errors, "inspection.flight.rel_tolerance", in.flight.rel_tolerance, kFlightRelTolerance);
  } else if (in.flight.rel_tolerance) {
    errors.push_back({"inspection.flight.rel_tolerance", "applies only with integrator INTEGRATOR_RKF78"});
  }
}

// The one table from a mode to its module, in the order of In::Mode's alternatives: a mode
// either runs as one stream of samples or plans independent units (units.h).
struct ModeEntry {
  void (*validate)(const In&, const JobTiming&, const JobLimits&, Errors&);
  RunOutcome (*run)(const In&, const JobTiming&, SampleSink&, RunControl&);
  std::unique_ptr<UnitPlan> (*plan)(const In&, const JobTiming&);
};

constexpr ModeEntry kModes[] = {
    {validate_passive, run_passive, nullptr},
    {validate_design, run_design, nullptr},
    {validate_theta_scan, nullptr, plan_theta_scan},
    {validate_design_table, nullptr, plan_design_table},
    {validate_monte_carlo, nullptr, plan_monte_carlo},
    {validate_error_sweep, nullptr, plan_error_sweep},
    {validate_perturbation_sweep, nullptr, plan_perturbation_sweep},
    {validate_design_family, run_design_family, nullptr},
    {validate_size_scan, nullptr, plan_size_scan},
    {validate_continuous_control, nullptr, plan_continuous_control},
    {validate_impulse_maintenance, nullptr, plan_impulse_maintenance},
};
static_assert(std::size(kModes) == std::variant_size_v<In::Mode>, "one entry per mode");

const ModeEntry& entry_of(const In::Mode& mode) { return kModes[mode.index()]; }

void require_valid(const In& in, const JobTiming& timing) {
  if (!validate_inspection_scenario(in, timing, JobLimits::unbounded()).empty()) {
    throw std::invalid_argument("inspection scenario input is invalid");
  }
}

}  // namespace

std::vector<FieldError> validate_inspection_scenario(const In& in, const JobTiming& timing, const JobLimits& limits) {
  std::vector<FieldError> errors;
  validate_shared(in, errors);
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
