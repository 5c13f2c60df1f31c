#include "engine/scenario/orbit_scenario.h"

#include <array>
#include <cmath>
#include <sstream>
#include <stdexcept>

#include <Eigen/Core>

#include "engine/core/constants.h"
#include "engine/integrate/rk4.h"

namespace orbitlab::scenario {

namespace {

using constants::kDegToRad;
using constants::kPi;
using constants::kRadToDeg;
using Eigen::Vector3d;
using State6 = Eigen::Matrix<double, 6, 1>;

constexpr double kKm = 1000.0;
// RK4 needs enough steps per revolution to be meaningful; fewer is rejected as an input error.
constexpr double kMinStepsPerRevolution = 20.0;
constexpr double kMaxStep_s = 3600.0;

std::string describe(double value) {
  std::ostringstream out;
  out << value;
  return out.str();
}

bool finite(double v) { return std::isfinite(v); }

struct SizeSI {
  double a_m;
  double e;
};

SizeSI orbit_size(const OrbitScenarioInput& in) {
  const double re = constants::kEarthEquatorialRadius_m;
  if (in.perigee_altitude_km) {
    const double rp = re + *in.perigee_altitude_km * kKm;
    const double ra = re + *in.apogee_altitude_km * kKm;
    return {0.5 * (rp + ra), (ra - rp) / (ra + rp)};
  }
  return {*in.semi_major_axis_km * kKm, *in.eccentricity};
}

void validate_size(const OrbitScenarioInput& in, std::vector<FieldError>& errors,
                   bool& size_ok) {
  size_ok = false;
  const bool apsides = in.perigee_altitude_km || in.apogee_altitude_km;
  const bool a_e = in.semi_major_axis_km || in.eccentricity;
  if (apsides && a_e) {
    errors.push_back({"orbit", "give either perigee_altitude_km and apogee_altitude_km, or "
                               "semi_major_axis_km and eccentricity, not both"});
    return;
  }
  if (!apsides && !a_e) {
    errors.push_back({"orbit.perigee_altitude_km",
                      "required (with apogee_altitude_km), or give semi_major_axis_km and "
                      "eccentricity"});
    return;
  }
  if (apsides) {
    if (!in.perigee_altitude_km) {
      errors.push_back({"orbit.perigee_altitude_km", "required with apogee_altitude_km"});
      return;
    }
    if (!in.apogee_altitude_km) {
      errors.push_back({"orbit.apogee_altitude_km", "required with perigee_altitude_km"});
      return;
    }
    const double hp = *in.perigee_altitude_km, ha = *in.apogee_altitude_km;
    if (!finite(hp) || hp < 0) {
      errors.push_back({"orbit.perigee_altitude_km",
                        "must be >= 0: a perigee of " + describe(hp) +
                            " km is below the Earth's surface"});
      return;
    }
    if (!finite(ha) || ha < hp) {
      errors.push_back({"orbit.apogee_altitude_km",
                        "must be >= perigee_altitude_km (" + describe(hp) + " km)"});
      return;
    }
    size_ok = true;
    return;
  }
  if (!in.semi_major_axis_km) {
    errors.push_back({"orbit.semi_major_axis_km", "required with eccentricity"});
    return;
  }
  if (!in.eccentricity) {
    errors.push_back({"orbit.eccentricity", "required with semi_major_axis_km"});
    return;
  }
  const double a_km = *in.semi_major_axis_km, e = *in.eccentricity;
  if (!finite(e) || e < 0 || e >= 1) {
    errors.push_back({"orbit.eccentricity",
                      "must be in [0, 1) for a bound orbit, got " + describe(e)});
    return;
  }
  if (!finite(a_km) || a_km <= 0) {
    errors.push_back({"orbit.semi_major_axis_km", "must be a positive number of km"});
    return;
  }
  const double perigee_alt_km = a_km * (1 - e) - constants::kEarthEquatorialRadius_m / kKm;
  if (perigee_alt_km < 0) {
    errors.push_back({"orbit.semi_major_axis_km",
                      "perigee altitude a(1-e) - R_E = " + describe(perigee_alt_km) +
                          " km is below the Earth's surface"});
    return;
  }
  size_ok = true;
}

// Specific orbital energy v^2/2 - U, conserved by both gravity models in the inertial frame
// (the J2 field is axially symmetric and the frame does not rotate).
double specific_energy(const environment::GravityModel& g, const State6& x) {
  return 0.5 * x.tail<3>().squaredNorm() - g.potential(x.head<3>());
}

}  // namespace

std::vector<FieldError> validate_orbit_scenario(const OrbitScenarioInput& in,
                                                const JobTiming& timing,
                                                const JobLimits& limits) {
  std::vector<FieldError> errors;
  validate_timing(timing, limits, errors);
  bool size_ok = false;
  validate_size(in, errors, size_ok);
  if (!finite(in.inclination_deg) || in.inclination_deg < 0 || in.inclination_deg > 180) {
    errors.push_back({"orbit.inclination_deg", "must be in [0, 180] deg"});
  }
  const std::array<std::pair<const char*, double>, 3> angles = {
      {{"orbit.raan_deg", in.raan_deg},
       {"orbit.arg_perigee_deg", in.arg_perigee_deg},
       {"orbit.initial_arg_latitude_deg", in.initial_arg_latitude_deg}}};
  for (const auto& [path, value] : angles) {
    if (!finite(value)) errors.push_back({path, "must be a finite angle in degrees"});
  }
  if (in.step_s) {
    if (!finite(*in.step_s) || *in.step_s <= 0 || *in.step_s > kMaxStep_s) {
      errors.push_back({"orbit.step_s", "must be in (0, " + describe(kMaxStep_s) + "] s"});
    } else if (size_ok) {
      const SizeSI size = orbit_size(in);
      const double period = 2 * kPi * std::sqrt(std::pow(size.a_m, 3) / constants::kEarthMu_m3_s2);
      if (*in.step_s > period / kMinStepsPerRevolution) {
        errors.push_back({"orbit.step_s", "too large: RK4 needs at least 20 steps per "
                                          "revolution (period " + describe(period) + " s)"});
      }
    }
  }
  const double step = in.step_s.value_or(kDefaultOrbitStep_s);
  if (finite(timing.duration_s) && timing.duration_s > 0 && step > 0 &&
      timing.duration_s / step > limits.max_integration_steps) {
    errors.push_back({"orbit.step_s", "gives more than " + describe(limits.max_integration_steps) +
                                          " integration steps; use a larger step or a shorter "
                                          "duration"});
  }
  return errors;
}

orbit::KeplerElements initial_elements(const OrbitScenarioInput& in) {
  const SizeSI size = orbit_size(in);
  orbit::KeplerElements el;
  el.semi_major_axis_m = size.a_m;
  el.eccentricity = size.e;
  el.inclination_rad = in.inclination_deg * kDegToRad;
  el.raan_rad = orbit::wrap_two_pi(in.raan_deg * kDegToRad);
  el.arg_perigee_rad = orbit::wrap_two_pi(in.arg_perigee_deg * kDegToRad);
  el.arg_latitude_rad = orbit::wrap_two_pi(in.initial_arg_latitude_deg * kDegToRad);
  el.true_anomaly_rad = orbit::wrap_two_pi(el.arg_latitude_rad - el.arg_perigee_rad);
  return el;
}

std::vector<ColumnInfo> orbit_columns() {
  return {{"x", "km"},
          {"y", "km"},
          {"z", "km"},
          {"vx", "km/s"},
          {"vy", "km/s"},
          {"vz", "km/s"},
          {"altitude", "km"},
          {"semi_major_axis", "km"},
          {"eccentricity", "1"},
          {"inclination", "deg"},
          {"raan", "deg"},
          {"arg_perigee", "deg"},
          {"arg_latitude", "deg"},
          {"energy_drift", "1"}};
}

RunOutcome run_orbit_scenario(const OrbitScenarioInput& in, const JobTiming& timing,
                              SampleSink& sink, RunControl& control) {
  if (!validate_orbit_scenario(in, timing, JobLimits{}).empty()) {
    throw std::invalid_argument("orbit scenario input is invalid");
  }
  const auto gravity = environment::make_gravity(environment::earth_gravity_settings(in.gravity));
  const double mu = gravity->mu();
  const double step = in.step_s.value_or(kDefaultOrbitStep_s);

  const orbit::CartesianState s0 = orbit::state_from_elements(initial_elements(in), mu);
  State6 x;
  x << s0.r_m, s0.v_m_s;
  const auto derivative = [&gravity](double, const State6& y) {
    State6 dy;
    dy << y.tail<3>(), gravity->acceleration(y.head<3>());
    return dy;
  };

  const double energy0 = specific_energy(*gravity, x);
  const auto columns = orbit_columns();
  sink.on_columns(columns);
  std::vector<double> row(columns.size());

  RunOutcome outcome;
  double t = 0;
  double max_abs_drift = 0;
  double raan_unwrapped = 0, previous_raan = 0;
  orbit::KeplerElements el{};
  for (double t_sample : sample_times(timing)) {
    while (t < t_sample) {
      if (control.stop_requested()) {
        outcome.status = RunStatus::kCancelled;
        return outcome;
      }
      const double h = (t_sample - t < step * (1.0 + 1e-12)) ? t_sample - t : step;
      x = integrate::rk4_step(derivative, t, x, h);
      t = (h == t_sample - t) ? t_sample : t + h;
      if (!x.allFinite()) {
        throw std::runtime_error("state became non-finite at t = " + describe(t) + " s");
      }
      if (x.head<3>().norm() < constants::kEarthEquatorialRadius_m * 0.99) {
        throw std::runtime_error("spacecraft reached the Earth's surface at t = " +
                                 describe(t) + " s");
      }
    }
    el = orbit::elements_from_state({x.head<3>(), x.tail<3>()}, mu);
    if (t_sample == 0) {
      previous_raan = el.raan_rad;
      raan_unwrapped = el.raan_rad;
    } else {
      raan_unwrapped += std::remainder(el.raan_rad - previous_raan, 2 * kPi);
      previous_raan = el.raan_rad;
    }
    const double drift = (specific_energy(*gravity, x) - energy0) / std::abs(energy0);
    max_abs_drift = std::max(max_abs_drift, std::abs(drift));
    row = {x[0] / kKm,
           x[1] / kKm,
           x[2] / kKm,
           x[3] / kKm,
           x[4] / kKm,
           x[5] / kKm,
           (x.head<3>().norm() - constants::kEarthEquatorialRadius_m) / kKm,
           el.semi_major_axis_m / kKm,
           el.eccentricity,
           el.inclination_rad * kRadToDeg,
           el.raan_rad * kRadToDeg,
           el.arg_perigee_rad * kRadToDeg,
           el.arg_latitude_rad * kRadToDeg,
           drift};
    sink.on_sample(t_sample, row);
    control.on_progress(t_sample / timing.duration_s);
  }

  const double initial_raan = initial_elements(in).raan_rad;
  const double days = timing.duration_s / 86400.0;
  outcome.summary = {
      {"final_semi_major_axis", el.semi_major_axis_m / kKm, "km"},
      {"final_eccentricity", el.eccentricity, "1"},
      {"final_inclination", el.inclination_rad * kRadToDeg, "deg"},
      {"final_raan", el.raan_rad * kRadToDeg, "deg"},
      {"final_arg_perigee", el.arg_perigee_rad * kRadToDeg, "deg"},
      {"final_arg_latitude", el.arg_latitude_rad * kRadToDeg, "deg"},
      {"final_altitude", (x.head<3>().norm() - constants::kEarthEquatorialRadius_m) / kKm, "km"},
      {"relative_energy_drift", (specific_energy(*gravity, x) - energy0) / std::abs(energy0), "1"},
      {"max_abs_relative_energy_drift", max_abs_drift, "1"},
      {"raan_drift_rate", (raan_unwrapped - initial_raan) * kRadToDeg / days, "deg/day"},
  };
  return outcome;
}

}  // namespace orbitlab::scenario
