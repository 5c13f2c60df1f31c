#include "engine/scenario/orbit_scenario.h"

#include <algorithm>
#include <array>
#include <limits>
#include <cmath>
#include <sstream>
#include <stdexcept>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "engine/core/constants.h"
#include "engine/core/frames.h"
#include "engine/core/time.h"
#include "engine/environment/spherical_harmonics.h"
#include "engine/orbit/force_model.h"
#include "engine/scenario/validation.h"

namespace orbitlab::scenario {

namespace {

using constants::kDegToRad;
using constants::kPi;
using constants::kRadToDeg;
using Eigen::Vector3d;

constexpr double kKm = 1000.0;
// RK4 needs enough steps per revolution to be meaningful; fewer is rejected as an input error.
constexpr double kMinStepsPerRevolution = 20.0;
constexpr double kMaxStep_s = 3600.0;
// Apogees beyond: an Earth orbit the models do not mean (the Moon is at 384 000 km), and sizes
// whose period overflows the step arithmetic.
constexpr double kMaxAltitude_km = 1e6;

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
    if (ha > kMaxAltitude_km) {
      errors.push_back({"orbit.apogee_altitude_km", "must be at most " + describe(kMaxAltitude_km) + " km"});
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
  if (a_km * (1 + e) - constants::kEarthEquatorialRadius_m / kKm > kMaxAltitude_km) {
    errors.push_back({"orbit.semi_major_axis_km", "its apogee a(1+e) - R_E must be at most " + describe(kMaxAltitude_km) + " km"});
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

// Each setting's range, written once.
constexpr Interval kStep_s{0, kMaxStep_s, true, false};
constexpr Interval kRelTolerance{1e-14, 1e-6};
constexpr Interval kCdAreaOverMass_m2_kg{0, 1, true, false};
constexpr Interval kSolarFlux_sfu{50, 400};  // F10.7 and its 81-day mean, as GOST 25645.166 tabulates
constexpr Interval kAp_nT{0, 400};

void validate_drag(const OrbitScenarioInput& in, const DragInput& d, bool size_ok, std::vector<FieldError>& errors) {
  require_in(errors, "orbit.drag.cd_area_over_mass_m2_kg", d.cd_area_over_mass_m2_kg, kCdAreaOverMass_m2_kg, "m^2/kg");
  require_in(errors, "orbit.drag.f10_7_sfu", d.f10_7_sfu, kSolarFlux_sfu, "sfu");
  require_in(errors, "orbit.drag.f81_sfu", d.f81_sfu, kSolarFlux_sfu, "sfu");
  require_in(errors, "orbit.drag.ap", d.ap, kAp_nT, "nT");
  if (!d.ap_history.empty()) {
    require(errors, "orbit.drag.ap_history", d.atmosphere == environment::AtmosphereKind::kNrlmsise00,
            "a 3-hour ap history is read by ATMOSPHERE_NRLMSISE00 only");
    require(errors, "orbit.drag.ap_history", d.ap_history.size() == 7,
            "NRLMSISE-00's ap history has 7 elements (daily Ap, the 3-hour ap now, 3, 6 and 9 h before, the means "
            "of 12-33 h and 36-57 h before); " + std::to_string(d.ap_history.size()) + " given");
    for (std::size_t k = 0; d.ap_history.size() == 7 && k < 7; ++k) {
      require_in(errors, "orbit.drag.ap_history[" + std::to_string(k) + "]", d.ap_history[k], kAp_nT, "nT");
    }
  }
  if (size_ok && d.atmosphere == environment::AtmosphereKind::kGost2004) {
    const SizeSI size = orbit_size(in);
    const double perigee_km = (size.a_m * (1 - size.e) - constants::kEarthEquatorialRadius_m) / kKm;
    require(errors, "orbit.drag", perigee_km >= environment::GostAtmosphere::kMinHeight_km,
            "the GOST atmosphere starts at 120 km; this perigee is at " + describe(perigee_km) + " km");
  }
}

time::JulianDate epoch_of(const OrbitScenarioInput& in) {
  return time::julian_date(time::parse_iso8601(in.epoch_utc.empty() ? kDefaultEpochUtc : in.epoch_utc));
}

}  // namespace

orbit::ForceModelSettings force_model_settings(const OrbitScenarioInput& in) {
  orbit::ForceModelSettings s;
  s.gravity = in.gravity;
  s.degree = in.gravity_degree.value_or(kDefaultGravityDegree);
  s.order = in.gravity_order.value_or(s.degree);
  s.epoch_utc = epoch_of(in);
  if (in.drag) {
    orbit::DragSettings drag;
    drag.atmosphere.kind = in.drag->atmosphere;
    environment::SpaceWeather& weather = drag.atmosphere.weather;
    weather.f10_7 = in.drag->f10_7_sfu;
    weather.f81 = in.drag->f81_sfu;
    weather.kp = environment::kp_from_ap(in.drag->ap);
    weather.kp_is_three_hourly = false;
    weather.ap = in.drag->ap;
    if (in.drag->ap_history.size() == 7) {
      std::array<double, 7> history{};
      std::copy(in.drag->ap_history.begin(), in.drag->ap_history.end(), history.begin());
      weather.ap_history = history;
    }
    drag.cd_area_over_mass_m2_kg = in.drag->cd_area_over_mass_m2_kg;
    s.drag = drag;
  }
  s.sun = in.sun_gravity;
  s.moon = in.moon_gravity;
  s.moon_ephemeris = in.moon_two_body_s1 ? orbit::ForceModelSettings::MoonEphemeris::kTwoBodyS1
                                         : orbit::ForceModelSettings::MoonEphemeris::kSeries;
  return s;
}

std::vector<FieldError> validate_orbit_scenario(const OrbitScenarioInput& in,
                                                const JobTiming& timing,
                                                const JobLimits& limits) {
  std::vector<FieldError> errors;
  validate_timing(timing, limits, errors);
  bool size_ok = false;
  validate_size(in, errors, size_ok);
  require_in(errors, "orbit.inclination_deg", in.inclination_deg, ranges::kInclination_deg, "deg");
  require_angle(errors, "orbit.raan_deg", in.raan_deg);
  require_angle(errors, "orbit.arg_perigee_deg", in.arg_perigee_deg);
  require_angle(errors, "orbit.initial_arg_latitude_deg", in.initial_arg_latitude_deg);
  if (in.step_s) {
    require_in(errors, "orbit.step_s", *in.step_s, kStep_s, "s");
    if (size_ok && kStep_s.contains(*in.step_s)) {
      const SizeSI size = orbit_size(in);
      const double period = 2 * kPi * std::sqrt(std::pow(size.a_m, 3) / constants::kEarthMu_m3_s2);
      require(errors, "orbit.step_s", *in.step_s <= period / kMinStepsPerRevolution,
              "too large: RK4 needs at least 20 steps per revolution (period " + describe(period) + " s)");
    }
  }
  if (in.gravity == OrbitGravity::kSphericalHarmonics) {
    const int degree = in.gravity_degree.value_or(kDefaultGravityDegree);
    if (degree < 0 || degree > environment::kEgm96MaxDegree) {
      errors.push_back({"orbit.gravity_degree",
                        "must be in 0.." + std::to_string(environment::kEgm96MaxDegree) +
                            " (EGM96 as compiled in)"});
    } else if (in.gravity_order && (*in.gravity_order < 0 || *in.gravity_order > degree)) {
      errors.push_back({"orbit.gravity_order", "must be in 0..gravity_degree (" +
                                                   std::to_string(degree) + ")"});
    }
  } else if (in.gravity_degree || in.gravity_order) {
    errors.push_back({in.gravity_degree ? "orbit.gravity_degree" : "orbit.gravity_order",
                      "applies only with gravity GRAVITY_SPHERICAL_HARMONICS"});
  }
  if (in.moon_two_body_s1 && !in.moon_gravity) {
    errors.push_back({"orbit.moon_ephemeris", "applies only with moon_gravity"});
  }
  if (in.rel_tolerance) {
    if (!in.adaptive) {
      errors.push_back({"orbit.rel_tolerance", "applies only with integrator INTEGRATOR_RKF78"});
    } else {
      require_in(errors, "orbit.rel_tolerance", *in.rel_tolerance, kRelTolerance);
    }
  }
  if (in.drag) validate_drag(in, *in.drag, size_ok, errors);
  require_epoch_utc(errors, "orbit.epoch_utc", in.epoch_utc);
  const double step = in.step_s.value_or(kDefaultOrbitStep_s);
  if (finite(timing.duration_s) && timing.duration_s > 0 && step > 0 &&
      timing.duration_s / step > limits.max_integration_steps) {
    errors.push_back({"orbit.step_s", "gives more than " + describe(limits.max_integration_steps) +
                                          " integration steps; use a larger step or a shorter "
                                          "duration"});
  }
  return errors;
}

kepler::Elements initial_elements(const OrbitScenarioInput& in) {
  const SizeSI size = orbit_size(in);
  kepler::Elements el;
  el.semi_major_axis_m = size.a_m;
  el.eccentricity = size.e;
  el.inclination_rad = in.inclination_deg * kDegToRad;
  el.raan_rad = kepler::wrap_two_pi(in.raan_deg * kDegToRad);
  el.arg_perigee_rad = kepler::wrap_two_pi(in.arg_perigee_deg * kDegToRad);
  el.arg_latitude_rad = kepler::wrap_two_pi(in.initial_arg_latitude_deg * kDegToRad);
  el.true_anomaly_rad = kepler::wrap_two_pi(el.arg_latitude_rad - el.arg_perigee_rad);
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
          {"mean_semi_major_axis", "km"},
          {"eccentricity", "1"},
          {"inclination", "deg"},
          {"raan", "deg"},
          {"arg_perigee", "deg"},
          {"arg_latitude", "deg"},
          {"latitude", "deg"},
          {"longitude", "deg"},
          {"energy_drift", "1"}};
}

RunOutcome run_orbit_scenario(const OrbitScenarioInput& in, const JobTiming& timing,
                              SampleSink& sink, RunControl& control) {
  if (!validate_orbit_scenario(in, timing, JobLimits::unbounded()).empty()) {
    throw std::invalid_argument("orbit scenario input is invalid");
  }
  orbit::ForceModelSettings force_settings = force_model_settings(in);
  force_settings.sun_table_span_s = timing.duration_s;
  const orbit::ForceModel forces(force_settings);
  const double mu = forces.mu();
  const double step = in.step_s.value_or(kDefaultOrbitStep_s);
  const kepler::CartesianState s0 = kepler::state_from_elements(initial_elements(in), mu);
  orbit::IntegratorSettings integrator;
  integrator.kind = in.adaptive ? orbit::IntegratorSettings::Kind::kRkf78 : orbit::IntegratorSettings::Kind::kRk4;
  integrator.step_s = step;
  integrator.rel_tolerance = in.rel_tolerance.value_or(kDefaultRelTolerance);
  // Absolute floor in metres and m/s: far below what the relative tolerance asks at orbital scale.
  integrator.abs_tolerance = 1e-9;
  orbit::CenterOfMassPropagator propagator(forces, in.formulation, {s0.r_m, s0.v_m_s}, integrator);
  frames::State x{s0.r_m, s0.v_m_s};
  double x_time = 0;  // the time x is the state at

  const double energy0 = forces.energy_integral(0.0, x.r, x.v);
  const auto columns = orbit_columns();
  sink.on_columns(columns);
  std::vector<double> row(columns.size());

  RunOutcome outcome;
  std::vector<std::pair<double, double>> semi_major_axis_history;
  // Moving mean of a over the last revolution: averages out the short-period J2 terms so that
  // the secular decay shows in the samples. Undefined (NaN) until one revolution has passed.
  const double revolution_s =
      2 * kPi * std::sqrt(std::pow(initial_elements(in).semi_major_axis_m, 3) / mu);
  std::size_t window_start = 0;
  double window_sum = 0;
  double t = 0;
  double max_abs_drift = 0;
  double raan_unwrapped = 0, previous_raan = 0;
  kepler::Elements el{};
  for (double t_sample : sample_times(timing)) {
    while (t < t_sample) {
      if (control.stop_requested()) {
        outcome.status = RunStatus::kCancelled;
        return outcome;
      }
      try {
        // RK4 lands on every sample; RKF78 steps freely and samples by dense output.
        propagator.step(in.adaptive ? timing.duration_s : t_sample);
      } catch (const std::domain_error& e) {
        throw std::runtime_error("stopped at t = " + describe(t) + " s: " + e.what());
      }
      t = propagator.time();
      x = propagator.state_at(t);
      x_time = t;
      if (!x.r.allFinite() || !x.v.allFinite()) {
        throw std::runtime_error("state became non-finite at t = " + describe(t) + " s");
      }
      if (x.r.norm() < constants::kEarthEquatorialRadius_m * 0.99) {
        throw std::runtime_error("spacecraft reached the Earth's surface at t = " +
                                 describe(t) + " s");
      }
    }
    // The sample's own state. Keyed on x's time, not the propagator's: the last adaptive step
    // may land on duration_s while an earlier sample is read from its dense output.
    if (x_time != t_sample) {
      x = propagator.state_at(t_sample);
      x_time = t_sample;
    }
    el = kepler::elements_from_state({x.r, x.v}, mu);
    if (t_sample == 0) {
      previous_raan = el.raan_rad;
      raan_unwrapped = el.raan_rad;
    } else {
      raan_unwrapped += std::remainder(el.raan_rad - previous_raan, 2 * kPi);
      previous_raan = el.raan_rad;
    }
    semi_major_axis_history.emplace_back(t_sample, el.semi_major_axis_m);
    window_sum += el.semi_major_axis_m;
    while (semi_major_axis_history[window_start].first < t_sample - revolution_s) {
      window_sum -= semi_major_axis_history[window_start++].second;
    }
    const double mean_a =
        t_sample + 1e-9 < revolution_s
            ? std::numeric_limits<double>::quiet_NaN()
            : window_sum / static_cast<double>(semi_major_axis_history.size() - window_start);
    const double drift = (forces.energy_integral(t_sample, x.r, x.v) - energy0) / std::abs(energy0);
    const frames::Spherical ground =
        frames::spherical_from_cartesian(forces.eci_to_ecef(t_sample) * x.r);
    max_abs_drift = std::max(max_abs_drift, std::abs(drift));
    row = {x.r.x() / kKm,
           x.r.y() / kKm,
           x.r.z() / kKm,
           x.v.x() / kKm,
           x.v.y() / kKm,
           x.v.z() / kKm,
           (x.r.norm() - constants::kEarthEquatorialRadius_m) / kKm,
           el.semi_major_axis_m / kKm,
           mean_a / kKm,
           el.eccentricity,
           el.inclination_rad * kRadToDeg,
           el.raan_rad * kRadToDeg,
           el.arg_perigee_rad * kRadToDeg,
           el.arg_latitude_rad * kRadToDeg,
           ground.latitude_rad * kRadToDeg,
           ground.longitude_rad * kRadToDeg,
           drift};
    sink.on_sample(t_sample, row);
    control.on_progress(t_sample / timing.duration_s);
  }

  const double initial_raan = initial_elements(in).raan_rad;
  // Secular change of a: means over the first and the last revolution remove the short-period
  // J2 terms (+-10 km at LEO) that make end-point differences useless.
  const double period = 2 * kPi * std::sqrt(std::pow(initial_elements(in).semi_major_axis_m, 3) / mu);
  std::optional<double> semi_major_axis_rate;
  if (timing.duration_s >= 2 * period) {
    double first = 0, last = 0;
    int n_first = 0, n_last = 0;
    for (const auto& [ts, a] : semi_major_axis_history) {
      if (ts <= period) first += a, ++n_first;
      if (ts >= timing.duration_s - period) last += a, ++n_last;
    }
    if (n_first >= 8 && n_last >= 8) {
      semi_major_axis_rate = (last / n_last - first / n_first) / kKm / ((timing.duration_s - period) / 86400.0);
    }
  }
  const double days = timing.duration_s / 86400.0;
  outcome.summary = {
      {"final_semi_major_axis", el.semi_major_axis_m / kKm, "km"},
      {"final_eccentricity", el.eccentricity, "1"},
      {"final_inclination", el.inclination_rad * kRadToDeg, "deg"},
      {"final_raan", el.raan_rad * kRadToDeg, "deg"},
      {"final_arg_perigee", el.arg_perigee_rad * kRadToDeg, "deg"},
      {"final_arg_latitude", el.arg_latitude_rad * kRadToDeg, "deg"},
      {"final_altitude", (x.r.norm() - constants::kEarthEquatorialRadius_m) / kKm, "km"},
      {"relative_energy_drift", (forces.energy_integral(t, x.r, x.v) - energy0) / std::abs(energy0), "1"},
      {"max_abs_relative_energy_drift", max_abs_drift, "1"},
      {"raan_drift_rate", (raan_unwrapped - initial_raan) * kRadToDeg / days, "deg/day"},
  };
  if (semi_major_axis_rate) {
    outcome.summary.push_back({"mean_semi_major_axis_rate", *semi_major_axis_rate, "km/day"});
  }
  return outcome;
}

}  // namespace orbitlab::scenario
