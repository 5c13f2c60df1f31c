#include "engine/scenario/inspection_scenario.h"

#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstdio>
#include <functional>
#include <stdexcept>

#include "engine/core/constants.h"
#include "engine/core/time.h"
#include "engine/integrate/rk4.h"
#include "engine/relative/continuous_control.h"
#include "engine/relative/impulse_correction.h"
#include "engine/relative/monte_carlo.h"
#include "engine/relative/passive_flight.h"
#include "engine/relative/perturbations.h"
#include "engine/environment/atmosphere.h"

namespace orbitlab::scenario {

namespace {

using Eigen::Vector3d;
using In = InspectionScenarioInput;
using constants::kDegToRad;
using constants::kRadToDeg;
constexpr double kDay = 86400;

bool finite3(const std::vector<double>& v) {
  return v.size() == 3 && std::isfinite(v[0]) && std::isfinite(v[1]) && std::isfinite(v[2]);
}

std::string number(double v) {
  char buffer[32];
  std::snprintf(buffer, sizeof buffer, "%g", v);
  return buffer;
}

relative::TargetOrbit target_of(const In& in, double arg_latitude_deg) {
  relative::TargetOrbit o;
  o.perigee_altitude_m = in.perigee_altitude_km * 1e3;
  o.eccentricity = in.eccentricity;
  o.inclination_rad = in.inclination_deg * kDegToRad;
  o.raan_rad = in.raan_deg * kDegToRad;
  o.arg_perigee_rad = in.arg_perigee_deg * kDegToRad;
  o.arg_latitude_rad = arg_latitude_deg * kDegToRad;
  return o;
}

double initial_arg_latitude_deg(const In& in) {
  if (!in.critical_argument) return in.arg_latitude_deg;
  return relative::critical_arguments_of_latitude(in.inclination_deg * kDegToRad).at(*in.critical_argument - 1) * kRadToDeg;
}

Vector3d initial_position(const In& in) {
  return in.initial_position_m.empty() ? Vector3d(5000, 0, 0)
                                       : Vector3d(in.initial_position_m[0], in.initial_position_m[1], in.initial_position_m[2]);
}

relative::RelativeState initial_state(const In& in, const relative::TargetPolar& p, double mu) {
  const Vector3d rho = initial_position(in);
  switch (in.velocity) {
    case In::Velocity::kHill: return {rho, relative::hill_velocity(p, rho)};
    case In::Velocity::kGiven:
      return {rho, Vector3d(in.initial_velocity_m_s[0], in.initial_velocity_m_s[1], in.initial_velocity_m_s[2])};
    case In::Velocity::kEnergyMatched: break;
  }
  return {rho, relative::energy_matched_velocity(p, rho, in.z_velocity_m_s, mu)};
}

orbit::ForceModel forces_of(const In& in, bool moon) {
  orbit::ForceModelSettings s;
  s.gravity = in.j2 ? orbit::ForceModelSettings::Gravity::kJ2 : orbit::ForceModelSettings::Gravity::kPointMass;
  s.epoch_utc = time::julian_date(time::parse_iso8601(in.epoch_utc.empty() ? kS1MoonEpochUtc : in.epoch_utc));
  s.moon = moon;
  s.moon_ephemeris = orbit::ForceModelSettings::MoonEphemeris::kTwoBodyS1;
  return orbit::ForceModel(s);
}

relative::PassiveFlightSettings flight_settings(const In& in) {
  relative::PassiveFlightSettings s;
  s.step_s = in.step_s.value_or(kDefaultInspectionStep_s);
  s.threshold = in.threshold.value_or(0.05);
  s.measure = in.deformation == In::Deformation::kCentreDrift      ? relative::DeformationMeasure::kCentreDrift
              : in.deformation == In::Deformation::kRevolutionSize ? relative::DeformationMeasure::kRevolutionSize
                                                                   : relative::DeformationMeasure::kAuto;
  return s;
}

const std::vector<ColumnInfo> kRelativeColumns = {
    {"x", "m"}, {"y", "m"}, {"z", "m"}, {"x_dot", "m/s"}, {"y_dot", "m/s"}, {"z_dot", "m/s"}, {"distance", "m"}};

std::vector<double> relative_row(const relative::RelativeState& rel) {
  return {rel.rho_m.x(),       rel.rho_m.y(),       rel.rho_m.z(),      rel.rho_dot_m_s.x(),
          rel.rho_dot_m_s.y(), rel.rho_dot_m_s.z(), rel.rho_m.norm()};
}

void add_initial_conditions(std::vector<SummaryMetric>& m, double theta0_deg, const relative::RelativeState& rel,
                            const relative::TargetPolar& p) {
  m.push_back({"theta0", theta0_deg, "deg"});
  m.push_back({"x_dot0", rel.rho_dot_m_s.x(), "m/s"});
  m.push_back({"y_dot0", rel.rho_dot_m_s.y(), "m/s"});
  m.push_back({"z_dot0", rel.rho_dot_m_s.z(), "m/s"});
  m.push_back({"y_dot0_hill", relative::hill_velocity(p, rel.rho_m).y(), "m/s"});
}

RunOutcome run_design(const In& in, const JobTiming& timing, SampleSink& sink, RunControl& control) {
  const double mu = relative::kS1EarthMu_m3_s2;
  const double theta0 = initial_arg_latitude_deg(in);
  const relative::TargetOrbit o = target_of(in, theta0);
  const relative::TargetPolar p = relative::target_polar(o, mu);
  const relative::RelativeState rel = initial_state(in, p, mu);
  const double a = (o.earth_radius_m + o.perigee_altitude_m) / (1 - o.eccentricity);
  const double period = 2 * constants::kPi * std::sqrt(a * a * a / mu);
  const double step = std::min(in.step_s.value_or(1.0), 10.0);
  const relative::NominalSizes sizes = relative::nominal_sizes(p, rel, mu, period, step);

  sink.on_columns(kRelativeColumns);
  relative::CentralFieldState s = relative::central_field_state(p, rel);
  const auto f = [mu](double, const relative::CentralFieldState& y) { return relative::central_field_derivative(y, mu); };
  double t = 0;
  for (double t_sample : sample_times(timing)) {
    if (control.stop_requested()) return {RunStatus::kCancelled, {}};
    s = integrate::rk4_advance(f, t, s, t_sample, step);
    t = t_sample;
    sink.on_sample(t, relative_row({s.head<3>(), s.segment<3>(3)}));
    control.on_progress(t / timing.duration_s);
  }
  RunOutcome out;
  add_initial_conditions(out.summary, theta0, rel, p);
  out.summary.push_back({"delta_y_dot0", std::abs(rel.rho_dot_m_s.y() - relative::hill_velocity(p, rel.rho_m).y()), "m/s"});
  out.summary.push_back({"rho_max", sizes.rho_max_m, "m"});
  out.summary.push_back({"rho_min", sizes.rho_min_m, "m"});
  out.summary.push_back({"target_energy", relative::target_energy(p, mu), "J/kg"});
  out.summary.push_back({"inspector_energy", relative::inspector_energy(p, rel, mu), "J/kg"});
  out.summary.push_back({"target_period", period, "s"});
  out.summary.push_back({"closure_after_one_period", sizes.closure_m, "m"});
  return out;
}

RunOutcome run_passive(const In& in, const JobTiming& timing, SampleSink& sink, RunControl& control) {
  const orbit::ForceModel forces = forces_of(in, in.moon);
  const double theta0 = initial_arg_latitude_deg(in);
  const relative::TargetOrbit o = target_of(in, theta0);
  const relative::TargetPolar p = relative::target_polar(o, forces.mu());
  const relative::RelativeState rel = initial_state(in, p, forces.mu());
  std::vector<ColumnInfo> columns = kRelativeColumns;
  columns.push_back({"deformation", "1"});
  // The nominal trajectory beside the perturbed one: the same start in a central field (1.1).
  for (const char* name : {"x_nominal", "y_nominal", "z_nominal"}) columns.push_back({name, "m"});
  sink.on_columns(columns);
  relative::CentralFieldState nominal = relative::central_field_state(p, rel);
  const double mu = forces.mu();
  const auto central = [mu](double, const relative::CentralFieldState& y) { return relative::central_field_derivative(y, mu); };
  double t_nominal = 0;
  const double step = in.step_s.value_or(kDefaultInspectionStep_s);
  const relative::PassiveFlightResult r = relative::run_passive_flight(
      forces, o, rel, flight_settings(in), timing.duration_s, timing.sample_interval_s, false,
      [&](const relative::PassiveSample& s) {
        if (control.stop_requested()) return false;
        nominal = integrate::rk4_advance(central, t_nominal, nominal, s.t_s, step);
        t_nominal = s.t_s;
        std::vector<double> row = relative_row(s.relative);
        row.push_back(s.deformation);
        row.insert(row.end(), {nominal[0], nominal[1], nominal[2]});
        sink.on_sample(s.t_s, row);
        control.on_progress(s.t_s / timing.duration_s);
        return true;
      });
  if (r.stopped) return {RunStatus::kCancelled, {}};
  RunOutcome out;
  add_initial_conditions(out.summary, theta0, rel, p);
  out.summary.push_back({"t_star", (r.t_star_s ? *r.t_star_s : r.duration_s) / kDay, "days"});
  out.summary.push_back({"t_star_reached", r.t_star_s ? 1.0 : 0.0, ""});
  out.summary.push_back({"region_exit", (r.region_exit_s ? *r.region_exit_s : r.duration_s) / kDay, "days"});
  out.summary.push_back({"region_exit_reached", r.region_exit_s ? 1.0 : 0.0, ""});
  out.summary.push_back({"rho_max", r.nominal.rho_max_m, "m"});
  out.summary.push_back({"rho_min", r.nominal.rho_min_m, "m"});
  out.summary.push_back({"max_deformation", r.max_deformation, ""});
  out.summary.push_back({"deformation_measure", r.measure == relative::DeformationMeasure::kCentreDrift ? 1.0 : 2.0, ""});
  return out;
}

RunOutcome run_scan(const In& in, const JobTiming& timing, SampleSink& sink, RunControl& control) {
  const bool both = in.scan_with_and_without_moon;
  const orbit::ForceModel forces = forces_of(in, in.moon && !both);
  const std::optional<orbit::ForceModel> with_moon = both ? std::optional<orbit::ForceModel>(forces_of(in, true)) : std::nullopt;
  sink.on_abscissa({"theta0", "deg"});
  std::vector<ColumnInfo> columns = {{"t_star", "days"}, {"t_star_reached", "1"}};
  if (both) columns.insert(columns.end(), {{"t_star_moon", "days"}, {"t_star_moon_reached", "1"}});
  sink.on_columns(columns);
  const relative::PassiveFlightSettings settings = flight_settings(in);
  bool cancelled = false;
  const auto t_star = [&](const orbit::ForceModel& model, double theta0) -> std::pair<double, bool> {
    const relative::TargetOrbit o = target_of(in, theta0);
    const relative::TargetPolar p = relative::target_polar(o, model.mu());
    const relative::PassiveFlightResult r = relative::run_passive_flight(
        model, o, initial_state(in, p, model.mu()), settings, timing.duration_s, timing.duration_s, true,
        [&](const relative::PassiveSample&) { return !(cancelled = control.stop_requested()); });
    return {(r.t_star_s ? *r.t_star_s : r.duration_s) / kDay, r.t_star_s.has_value()};
  };
  const int count = static_cast<int>(std::floor((in.scan_end_deg - in.scan_start_deg) / in.scan_step_deg + 1e-9)) + 1;
  double best_theta = in.scan_start_deg, best = -1;
  for (int k = 0; k < count; ++k) {
    const double theta0 = in.scan_start_deg + k * in.scan_step_deg;
    const auto [days, reached] = t_star(forces, theta0);
    std::vector<double> row = {days, reached ? 1.0 : 0.0};
    if (both) {
      const auto [moon_days, moon_reached] = t_star(*with_moon, theta0);
      row.insert(row.end(), {moon_days, moon_reached ? 1.0 : 0.0});
    }
    if (cancelled) return {RunStatus::kCancelled, {}};
    sink.on_sample(theta0, row);
    if (days > best) {
      best = days;
      best_theta = theta0;
    }
    control.on_progress(static_cast<double>(k + 1) / count);
  }
  RunOutcome out;
  out.summary.push_back({"best_theta0", best_theta, "deg"});
  out.summary.push_back({"best_t_star", best, "days"});
  const auto critical = relative::critical_arguments_of_latitude(in.inclination_deg * kDegToRad);
  for (std::size_t k = 0; k < critical.size(); ++k) {
    out.summary.push_back({"theta0_star_" + std::to_string(k + 1), critical[k] * kRadToDeg, "deg"});
  }
  return out;
}

RunOutcome run_table(const In& in, SampleSink& sink, RunControl& control) {
  const double mu = relative::kS1EarthMu_m3_s2;
  sink.on_abscissa({"x0", "m"});
  std::vector<ColumnInfo> columns;
  for (double e : in.table_eccentricities) {
    for (double h : in.table_perigee_altitudes_km) {
      const std::string block = "_h" + number(h) + "km_e" + number(e);
      columns.push_back({"y_dot0" + block, "m/s"});
      columns.push_back({"y_dot0_hill" + block, "m/s"});
      columns.push_back({"delta_y_dot0" + block, "m/s"});
    }
  }
  sink.on_columns(columns);
  for (double x0 : in.table_x0_m) {
    if (control.stop_requested()) return {RunStatus::kCancelled, {}};
    std::vector<double> row;
    for (double e : in.table_eccentricities) {
      for (double h : in.table_perigee_altitudes_km) {
        In at = in;
        at.perigee_altitude_km = h;
        at.eccentricity = e;
        // S1's tables: the target at perigee (so r' = 0 on the eccentric rows).
        const relative::TargetPolar p = relative::target_polar(target_of(at, at.arg_perigee_deg), mu);
        const Vector3d rho(x0, 0, 0);
        const double energy = relative::energy_matched_velocity(p, rho, 0, mu).y();
        const double hill = relative::hill_velocity(p, rho).y();
        row.insert(row.end(), {energy, hill, std::abs(energy - hill)});
      }
    }
    sink.on_sample(x0, row);
  }
  control.on_progress(1.0);
  return {};
}

Eigen::Vector3d three(const std::vector<double>& v) {
  if (v.empty()) return Vector3d::Zero();
  if (v.size() == 1) return Vector3d::Constant(v[0]);
  return Vector3d(v[0], v[1], v[2]);
}

relative::Dispersion dispersion_of(const In::Cycle& c) {
  relative::Dispersion d;
  d.sigma << three(c.sigma_position_m), three(c.sigma_velocity_m_s);
  d.correlation = relative::table_2_7_correlation(c.r_position_position, c.r_position_velocity);
  d.sigma_theta0_rad = c.sigma_theta0_deg * kDegToRad;
  return d;
}

std::string cycle_label(const In& in, std::size_t k) {
  return in.cycles[k].label.empty() ? "cycle" + std::to_string(k + 1) : in.cycles[k].label;
}

// What every trial of a Monte Carlo or an error sweep shares: the force model, the nominal target
// and the designed start.
struct TrialSetup {
  explicit TrialSetup(const In& in)
      : forces(forces_of(in, in.moon)),
        theta0_deg(initial_arg_latitude_deg(in)),
        target(target_of(in, theta0_deg)),
        polar(relative::target_polar(target, forces.mu())),
        start(initial_state(in, polar, forces.mu())),
        settings(flight_settings(in)) {}
  orbit::ForceModel forces;
  double theta0_deg;
  relative::TargetOrbit target;
  relative::TargetPolar polar;
  relative::RelativeState start;
  relative::PassiveFlightSettings settings;
};

// Section 2.4: per trial a row (the abscissa is the trial's index), per cycle its t*, whether
// (1.5) broke before the cap, and the drawn errors; per cycle the statistics in the summary.
RunOutcome run_monte_carlo(const In& in, const JobTiming& timing, SampleSink& sink, RunControl& control) {
  const TrialSetup setup(in);
  const orbit::ForceModel& forces = setup.forces;
  const double theta0 = setup.theta0_deg;
  const relative::TargetOrbit& target = setup.target;
  const relative::TargetPolar& p = setup.polar;
  const relative::RelativeState& start = setup.start;
  const relative::PassiveFlightSettings& settings = setup.settings;
  std::vector<relative::Dispersion> dispersions;
  std::vector<Eigen::Matrix<double, 6, 6>> factors;
  for (const auto& c : in.cycles) {
    dispersions.push_back(dispersion_of(c));
    factors.push_back(relative::dispersion_factor(dispersions.back()));
  }
  sink.on_abscissa({"run", "1"});
  std::vector<ColumnInfo> columns;
  for (std::size_t k = 0; k < in.cycles.size(); ++k) {
    const std::string l = "_" + cycle_label(in, k);
    for (ColumnInfo c : std::vector<ColumnInfo>{{"t_star", "days"}, {"t_star_reached", "1"}, {"dx0", "m"}, {"dy0", "m"},
                                                {"dz0", "m"}, {"dx_dot0", "m/s"}, {"dy_dot0", "m/s"}, {"dz_dot0", "m/s"},
                                                {"dtheta0", "deg"}}) {
      columns.push_back({c.name + l, c.unit});
    }
  }
  sink.on_columns(columns);
  std::vector<std::vector<double>> t_star(in.cycles.size());
  std::vector<std::vector<bool>> reached(in.cycles.size());
  // Trials are independent: computed a batch at a time through the caller's parallel_for, then
  // streamed in order. Trial j of a job equals trial 0 of the job with first_run = j.
  const int cycles = static_cast<int>(in.cycles.size());
  constexpr int kBatch = 64;
  std::vector<relative::TrialResult> batch;
  for (int begin = 0; begin < in.runs; begin += kBatch) {
    if (control.stop_requested()) return {RunStatus::kCancelled, {}};
    const int size = std::min(kBatch, in.runs - begin);
    batch.assign(static_cast<std::size_t>(size * cycles), {});
    std::atomic<bool> cancelled{false};
    control.parallel_for(size * cycles, [&](int task) {
      if (cancelled.load(std::memory_order_relaxed) || control.stop_requested()) {
        cancelled = true;
        return;
      }
      const int j = begin + task / cycles, k = task % cycles;
      const relative::TrialOffset offset =
          relative::draw_offset(dispersions[k], factors[k], relative::run_seed(in.seed, k, in.first_run + j));
      batch[static_cast<std::size_t>(task)] =
          relative::run_trial(forces, target, start, offset, settings, timing.duration_s, in.run_to_cap);
    });
    if (cancelled) return {RunStatus::kCancelled, {}};
    for (int i = 0; i < size; ++i) {
      std::vector<double> row;
      for (int k = 0; k < cycles; ++k) {
        const relative::TrialResult& r = batch[static_cast<std::size_t>(i * cycles + k)];
        t_star[k].push_back(r.t_star_s / kDay);
        reached[k].push_back(r.reached);
        row.insert(row.end(), {r.t_star_s / kDay, r.reached ? 1.0 : 0.0});
        for (int c = 0; c < 6; ++c) row.push_back(r.offset.state[c]);
        row.push_back(r.offset.theta0_rad * kRadToDeg);
      }
      sink.on_sample(in.first_run + begin + i, row);
    }
    control.on_progress(static_cast<double>(begin + size) / in.runs);
  }
  RunOutcome out;
  add_initial_conditions(out.summary, theta0, start, p);
  for (std::size_t k = 0; k < in.cycles.size(); ++k) {
    const relative::Statistics st = relative::statistics(t_star[k], reached[k]);
    const std::string l = "_" + cycle_label(in, k);
    for (const auto& [name, value] : std::vector<std::pair<std::string, double>>{
             {"t_star_mean", st.mean}, {"t_star_sd", st.standard_deviation}, {"t_star_min", st.minimum},
             {"t_star_p05", st.p05}, {"t_star_p25", st.p25}, {"t_star_median", st.p50}, {"t_star_p75", st.p75},
             {"t_star_p95", st.p95}, {"t_star_max", st.maximum}}) {
      out.summary.push_back({name + l, value, "days"});
    }
    out.summary.push_back({"t_star_reached_fraction" + l, st.reached_fraction, ""});
    // The histogram of figs 2.20-2.23: 20 equal bins from 0 to the largest t*.
    const double width = st.maximum > 0 ? st.maximum / 20 : 1.0;
    std::vector<int> counts(20, 0);
    for (double t : t_star[k]) ++counts[std::min<std::size_t>(19, static_cast<std::size_t>(t / width))];
    out.summary.push_back({"t_star_histogram_bin_width" + l, width, "days"});
    for (std::size_t b = 0; b < counts.size(); ++b) {
      out.summary.push_back({"t_star_histogram_" + std::to_string(b) + l, static_cast<double>(counts[b]), ""});
    }
    // The empirical distribution F(t*) of figs 2.24-2.27 at a few durations.
    for (double days : {0.25, 0.5, 1.0, 2.0, 5.0, 10.0}) {
      const auto below = std::count_if(t_star[k].begin(), t_star[k].end(), [days](double t) { return t <= days; });
      out.summary.push_back({"t_star_cdf_" + number(days) + "d" + l, static_cast<double>(below) / t_star[k].size(), ""});
    }
  }
  return out;
}

// Figs 2.17-2.19: t* from the nominal start with one error added, one sample per error value,
// the values through parallel_for.
RunOutcome run_error_sweep(const In& in, const JobTiming& timing, SampleSink& sink, RunControl& control) {
  const TrialSetup setup(in);
  static const ColumnInfo kQuantities[] = {{"dx0", "m"}, {"dy_dot0", "m/s"}, {"dtheta0", "deg"}};
  sink.on_abscissa(kQuantities[static_cast<int>(in.sweep_quantity)]);
  sink.on_columns({{"t_star", "days"}, {"t_star_reached", "1"}});
  const int count = static_cast<int>(in.sweep_errors.size());
  std::vector<relative::TrialResult> results(static_cast<std::size_t>(count));
  std::atomic<bool> cancelled{false};
  control.parallel_for(count, [&](int k) {
    if (cancelled || control.stop_requested()) {
      cancelled = true;
      return;
    }
    relative::TrialOffset offset;
    const double e = in.sweep_errors[static_cast<std::size_t>(k)];
    switch (in.sweep_quantity) {
      case In::SweepQuantity::kX0: offset.state[0] = e; break;
      case In::SweepQuantity::kYDot0: offset.state[4] = e; break;
      case In::SweepQuantity::kTheta0: offset.theta0_rad = e * kDegToRad; break;
    }
    results[static_cast<std::size_t>(k)] = relative::run_trial(setup.forces, setup.target, setup.start, offset, setup.settings, timing.duration_s);
  });
  if (cancelled) return {RunStatus::kCancelled, {}};
  for (int k = 0; k < count; ++k) {
    const relative::TrialResult& r = results[static_cast<std::size_t>(k)];
    sink.on_sample(in.sweep_errors[static_cast<std::size_t>(k)], std::vector<double>{r.t_star_s / kDay, r.reached ? 1.0 : 0.0});
  }
  control.on_progress(1.0);
  RunOutcome out;
  add_initial_conditions(out.summary, setup.theta0_deg, setup.start, setup.polar);
  return out;
}

// Figs 2.12, 2.13: per altitude of a circular target, each disturbance alone — J2 for each
// nominal size, the Moon and differential drag for the reference start — as the revolution mean
// of the differential acceleration and as the t* it gives (capped at duration_s).
RunOutcome run_perturbation_sweep(const In& in, const JobTiming& timing, SampleSink& sink, RunControl& control) {
  In j2_only = in, moon_only = in;
  j2_only.j2 = true;
  moon_only.j2 = false;
  const orbit::ForceModel j2_field = forces_of(j2_only, false);
  const orbit::ForceModel moon_field = forces_of(moon_only, true);
  const double mu = j2_field.mu();
  const double theta0 = initial_arg_latitude_deg(in);
  const Vector3d reference = initial_position(in);
  const relative::PassiveFlightSettings settings = flight_settings(in);
  const environment::ExponentialAtmosphere atmosphere;
  const std::size_t sizes = in.sweep_x0_m.size(), drags = in.ballistic_differences_m2_kg.size();
  const auto ellipse = [](double x0) { return "_a" + number(2 * x0 / 1000) + "km"; };  // HCW: a = 2 x0
  const auto dsigma = [](double d) { return "_dsigma" + number(d); };

  sink.on_abscissa({"altitude", "km"});
  std::vector<ColumnInfo> columns = {{"density", "kg/m^3"}};
  for (double x0 : in.sweep_x0_m) columns.push_back({"accel_j2" + ellipse(x0), "m/s^2"});
  columns.push_back({"accel_moon", "m/s^2"});
  for (double d : in.ballistic_differences_m2_kg) columns.push_back({"accel_drag" + dsigma(d), "m/s^2"});
  for (double x0 : in.sweep_x0_m) columns.push_back({"t_star_j2" + ellipse(x0), "days"});
  columns.push_back({"t_star_moon", "days"});
  for (double d : in.ballistic_differences_m2_kg) columns.push_back({"t_star_drag" + dsigma(d), "days"});
  sink.on_columns(columns);

  // The J2 size whose t* the drag's is compared with: the one nearest the reference start.
  std::size_t nearest = 0;
  for (std::size_t k = 1; k < sizes; ++k) {
    if (std::abs(in.sweep_x0_m[k] - reference.norm()) < std::abs(in.sweep_x0_m[nearest] - reference.norm())) nearest = k;
  }
  std::vector<std::vector<double>> drag_minus_j2(drags);  // log10 t*_drag - log10 t*_J2
  const double cap_days = timing.duration_s / kDay;
  for (std::size_t a = 0; a < in.sweep_altitudes_km.size(); ++a) {
    if (control.stop_requested()) return {RunStatus::kCancelled, {}};
    const double h_km = in.sweep_altitudes_km[a];
    In at = in;
    at.perigee_altitude_km = h_km;
    at.eccentricity = 0;
    const relative::TargetOrbit target = target_of(at, theta0);
    const relative::TargetPolar polar = relative::target_polar(target, mu);
    const auto start_at = [&](const Vector3d& rho) {
      return relative::RelativeState{rho, relative::energy_matched_velocity(polar, rho, in.z_velocity_m_s, mu)};
    };
    const double density = in.drag_density_kg_m3.empty() ? atmosphere.density_at(h_km) : in.drag_density_kg_m3[a];
    std::vector<double> accel_j2(sizes), t_j2(sizes), t_drag(drags), accel_drag(drags);
    double accel_moon = 0, t_moon = 0;
    std::atomic<bool> cancelled{false};
    const auto t_star_days = [&](const orbit::ForceModel& field, const relative::RelativeState& start) {
      const relative::PassiveFlightResult r = relative::run_passive_flight(
          field, target, start, settings, timing.duration_s, timing.duration_s, true,
          [&](const relative::PassiveSample&) { return !(cancelled = cancelled || control.stop_requested()); });
      return (r.t_star_s ? *r.t_star_s : r.duration_s) / kDay;
    };
    // Tasks: the J2 flights (one per size), the Moon's flight, then the cheap part.
    control.parallel_for(static_cast<int>(sizes) + 2, [&](int task) {
      const std::size_t k = static_cast<std::size_t>(task);
      if (cancelled || control.stop_requested()) {
        cancelled = true;
      } else if (k < sizes) {
        const relative::RelativeState start = start_at(Vector3d(in.sweep_x0_m[k], 0, 0));
        accel_j2[k] = relative::mean_differential_accelerations(j2_field, moon_field, target, start, 10.0).j2_m_s2;
        t_j2[k] = t_star_days(j2_field, start);
      } else if (k == sizes) {
        const relative::RelativeState start = start_at(reference);
        accel_moon = relative::mean_differential_accelerations(j2_field, moon_field, target, start, 10.0).moon_m_s2;
        t_moon = t_star_days(moon_field, start);
      } else {
        const relative::RelativeState start = start_at(Vector3d(reference.x(), reference.y(), 0));
        const Eigen::Vector4d planar(start.rho_m.x(), start.rho_m.y(), start.rho_dot_m_s.x(), start.rho_dot_m_s.y());
        for (std::size_t d = 0; d < drags; ++d) {
          accel_drag[d] = relative::differential_drag_m_s2(density, in.ballistic_differences_m2_kg[d], polar.r_m, mu);
          const relative::PlanarDragFlightResult r = relative::run_planar_drag_flight(
              polar.r_m, mu, planar, accel_drag[d], settings.threshold, settings.step_s, timing.duration_s);
          t_drag[d] = (r.t_star_s ? *r.t_star_s : r.duration_s) / kDay;
          accel_drag[d] = std::abs(accel_drag[d]);
        }
      }
    });
    if (cancelled) return {RunStatus::kCancelled, {}};
    std::vector<double> row = {density};
    row.insert(row.end(), accel_j2.begin(), accel_j2.end());
    row.push_back(accel_moon);
    row.insert(row.end(), accel_drag.begin(), accel_drag.end());
    row.insert(row.end(), t_j2.begin(), t_j2.end());
    row.push_back(t_moon);
    row.insert(row.end(), t_drag.begin(), t_drag.end());
    sink.on_sample(h_km, row);
    if (sizes > 0) {
      for (std::size_t d = 0; d < drags; ++d) drag_minus_j2[d].push_back(std::log10(t_drag[d]) - std::log10(t_j2[nearest]));
    }
    control.on_progress(static_cast<double>(a + 1) / in.sweep_altitudes_km.size());
  }
  RunOutcome out;
  out.summary.push_back({"theta0", theta0, "deg"});
  out.summary.push_back({"reference_distance", reference.norm(), "m"});
  out.summary.push_back({"t_star_cap", cap_days, "days"});
  // Where the dominant disturbance changes: the altitude at which drag's t* meets J2's (for the
  // J2 size nearest the reference start), interpolated in log t* between sweep points.
  for (std::size_t d = 0; d < drags && sizes > 0; ++d) {
    const auto& g = drag_minus_j2[d];
    for (std::size_t a = 1; a < g.size(); ++a) {
      if ((g[a - 1] < 0) != (g[a] < 0)) {
        const double h0 = in.sweep_altitudes_km[a - 1], h1 = in.sweep_altitudes_km[a];
        out.summary.push_back({"drag_j2_crossover" + dsigma(in.ballistic_differences_m2_kg[d]),
                               h0 + (0 - g[a - 1]) / (g[a] - g[a - 1]) * (h1 - h0), "km"});
        break;
      }
    }
  }
  return out;
}

std::vector<Vector3d> starts_of(const In& in) {
  if (in.positions_m.empty()) return {initial_position(in)};
  std::vector<Vector3d> starts;
  for (std::size_t k = 0; k + 2 < in.positions_m.size(); k += 3) {
    starts.emplace_back(in.positions_m[k], in.positions_m[k + 1], in.positions_m[k + 2]);
  }
  return starts;
}

// "_x5km", "_y2km", "_x1km_y4km": the non-zero coordinates of a start.
std::string start_label(const Vector3d& rho) {
  std::string label;
  const char* axes[] = {"x", "y", "z"};
  for (int k = 0; k < 3; ++k) {
    if (rho[k] != 0) label += std::string("_") + axes[k] + number(rho[k] / 1000) + "km";
  }
  return label;
}

// Figs 2.1, 2.5-2.7: every combination of the listed eccentricities, theta_0 and starts (a
// dimension not listed takes the target's value and adds nothing to the names), each member's
// nominal trajectory by (1.1) on the job's time axis.
RunOutcome run_design_family(const In& in, const JobTiming& timing, SampleSink& sink, RunControl& control) {
  const double mu = relative::kS1EarthMu_m3_s2;
  struct Member {
    std::string label;
    relative::TargetPolar polar;
    relative::RelativeState start;
    double period_s;
  };
  const std::vector<double> es = in.family_eccentricities.empty() ? std::vector<double>{in.eccentricity} : in.family_eccentricities;
  const std::vector<double> thetas =
      in.family_arg_latitudes_deg.empty() ? std::vector<double>{initial_arg_latitude_deg(in)} : in.family_arg_latitudes_deg;
  std::vector<Member> members;
  for (double e : es) {
    for (double theta0 : thetas) {
      for (const Vector3d& rho : starts_of(in)) {
        In at = in;
        at.eccentricity = e;
        at.initial_position_m = {rho.x(), rho.y(), rho.z()};
        const relative::TargetOrbit o = target_of(at, theta0);
        const relative::TargetPolar p = relative::target_polar(o, mu);
        const double a = (o.earth_radius_m + o.perigee_altitude_m) / (1 - e);
        std::string label = (in.family_eccentricities.empty() ? "" : "_e" + number(e)) +
                            (in.family_arg_latitudes_deg.empty() ? "" : "_theta0_" + number(theta0)) +
                            (in.positions_m.empty() ? "" : start_label(rho));
        members.push_back({label.empty() ? "" : label, p, initial_state(at, p, mu), 2 * constants::kPi * std::sqrt(a * a * a / mu)});
      }
    }
  }
  std::vector<ColumnInfo> columns;
  for (const Member& m : members) {
    for (const char* axis : {"x", "y", "z"}) columns.push_back({axis + m.label, "m"});
  }
  sink.on_columns(columns);
  std::vector<relative::CentralFieldState> states;
  for (const Member& m : members) states.push_back(relative::central_field_state(m.polar, m.start));
  const auto f = [mu](double, const relative::CentralFieldState& y) { return relative::central_field_derivative(y, mu); };
  const double step = std::min(in.step_s.value_or(1.0), 10.0);
  double t = 0;
  std::vector<double> row(columns.size());
  for (double t_sample : sample_times(timing)) {
    if (control.stop_requested()) return {RunStatus::kCancelled, {}};
    for (std::size_t k = 0; k < states.size(); ++k) {
      states[k] = integrate::rk4_advance(f, t, states[k], t_sample, step);
      for (int c = 0; c < 3; ++c) row[3 * k + c] = states[k][c];
    }
    t = t_sample;
    sink.on_sample(t, row);
    control.on_progress(t / timing.duration_s);
  }
  RunOutcome out;
  for (const Member& m : members) {
    const relative::NominalSizes sizes = relative::nominal_sizes(m.polar, m.start, mu, m.period_s, step);
    out.summary.push_back({"y_dot0" + m.label, m.start.rho_dot_m_s.y(), "m/s"});
    out.summary.push_back({"rho_max" + m.label, sizes.rho_max_m, "m"});
    out.summary.push_back({"rho_min" + m.label, sizes.rho_min_m, "m"});
    out.summary.push_back({"target_period" + m.label, m.period_s, "s"});
  }
  return out;
}

// Figs 2.8-2.11: rho*max, rho*min of the nominal trajectory (one revolution by (1.1)) against
// theta_0, one pair of columns per start.
RunOutcome run_size_scan(const In& in, SampleSink& sink, RunControl& control) {
  const double mu = relative::kS1EarthMu_m3_s2;
  const std::vector<Vector3d> starts = starts_of(in);
  sink.on_abscissa({"theta0", "deg"});
  std::vector<ColumnInfo> columns;
  for (const char* name : {"rho_max", "rho_min"}) {
    for (const Vector3d& rho : starts) columns.push_back({name + start_label(rho), "m"});
  }
  sink.on_columns(columns);
  const int count = static_cast<int>(std::floor((in.scan_end_deg - in.scan_start_deg) / in.scan_step_deg + 1e-9)) + 1;
  const double step = std::min(in.step_s.value_or(10.0), 10.0);
  std::vector<double> row(columns.size());
  for (int k = 0; k < count; ++k) {
    if (control.stop_requested()) return {RunStatus::kCancelled, {}};
    const double theta0 = in.scan_start_deg + k * in.scan_step_deg;
    const relative::TargetOrbit o = target_of(in, theta0);
    const relative::TargetPolar p = relative::target_polar(o, mu);
    const double a = (o.earth_radius_m + o.perigee_altitude_m) / (1 - o.eccentricity);
    const double period = 2 * constants::kPi * std::sqrt(a * a * a / mu);
    for (std::size_t j = 0; j < starts.size(); ++j) {
      In at = in;
      at.initial_position_m = {starts[j].x(), starts[j].y(), starts[j].z()};
      const relative::NominalSizes sizes = relative::nominal_sizes(p, initial_state(at, p, mu), mu, period, step);
      row[j] = sizes.rho_max_m;
      row[starts.size() + j] = sizes.rho_min_m;
    }
    sink.on_sample(theta0, row);
    control.on_progress(static_cast<double>(k + 1) / count);
  }
  return {};
}

// Cases two at a time through parallel_for: both cores busy, progress between pairs (progress
// is reported from the calling thread only). False when cancelled.
bool run_in_pairs(int count, const std::function<void(int)>& run_case, const std::atomic<bool>& cancelled, RunControl& control,
                  double progress_share) {
  for (int begin = 0; begin < count; begin += 2) {
    const int size = std::min(2, count - begin);
    control.parallel_for(size, [&](int j) { run_case(begin + j); });
    if (cancelled || control.stop_requested()) return false;
    control.on_progress(static_cast<double>(begin + size) / count * progress_share);
  }
  return true;
}


// A case's label names its columns and metrics: required and distinct when there are several.
template <class Case>
void validate_case_label(const std::vector<Case>& cases, std::size_t k, const std::string& path, std::vector<FieldError>& errors) {
  const std::string& label = cases[k].label;
  if (cases.size() > 1 || !label.empty()) {
    if (label.empty() || label.find_first_not_of("abcdefghijklmnopqrstuvwxyz0123456789_.-") != std::string::npos) {
      errors.push_back({path + ".label", "each case needs a label of lower-case letters, digits, '_', '-' and '.'"});
    }
  }
  for (std::size_t j = 0; j < k; ++j) {
    if (cases[j].label == label) errors.push_back({path + ".label", "labels must differ"});
  }
}

// Chapter 4: every case by relative::run_continuous_control on the job's time grid (NaN after a
// shorter case's horizon), its columns and metrics suffixed with its label.
struct ResolvedControlCase {
  std::string suffix;
  double r_m = 0, density_kg_m3 = 0;
  Eigen::Vector4d start;
  relative::ContinuousControlSettings settings;
};

ResolvedControlCase resolve_control_case(const In& in, const In::ControlCase& c) {
  const double mu = relative::kS1EarthMu_m3_s2;
  ResolvedControlCase out;
  out.suffix = c.label.empty() ? "" : "_" + c.label;
  out.r_m = relative::kS1EarthRadius_m + 1e3 * c.perigee_altitude_km.value_or(in.perigee_altitude_km);
  const Vector3d rho = c.x0_m ? Vector3d(*c.x0_m, 0, 0) : Vector3d(initial_position(in).x(), initial_position(in).y(), 0);
  const double n = std::sqrt(mu / std::pow(out.r_m, 3));
  const Vector3d v = relative::energy_matched_velocity({out.r_m, 0, 0, n}, rho, 0, mu);  // (2.8), planar
  out.start << rho.x(), rho.y(), v.x(), v.y();
  const In::Control& k = c.control;
  out.density_kg_m3 = k.density_kg_m3 ? *k.density_kg_m3
                                      : environment::ExponentialAtmosphere().density_at((out.r_m - relative::kS1EarthRadius_m) / 1e3);
  relative::ContinuousControlSettings& s = out.settings;
  s.law = k.law;
  s.channels = k.channels;
  s.terminal_weight = k.terminal_weight;
  s.velocity_weight = k.velocity_weight;
  s.horizon_s = k.horizon_s;
  s.resolve_interval_s = k.resolve_count ? k.horizon_s / *k.resolve_count : k.resolve_interval_s;
  s.step_s = k.step_s;
  s.drag_m_s2 = relative::differential_drag_m_s2(out.density_kg_m3, k.ballistic_difference_m2_kg, out.r_m, mu);
  s.max_accel_m_s2 = k.max_accel_m_s2;
  if (const relative::Thruster* t = k.thruster.empty() ? nullptr : relative::find_thruster(k.thruster)) s.max_accel_m_s2 = t->max_accel_m_s2;
  s.nadir_only = k.nadir_only;
  s.controlled = !k.uncontrolled;
  s.hold_control = !k.continuous_feedback;
  return out;
}

std::vector<In::ControlCase> control_cases_of(const In& in) {
  return in.control_cases.empty() ? std::vector<In::ControlCase>{{}} : in.control_cases;
}

double longest_horizon(const In& in) {
  double horizon = 0;
  for (const In::ControlCase& c : control_cases_of(in)) horizon = std::max(horizon, c.control.horizon_s);
  return horizon;
}

RunOutcome run_continuous_control(const In& in, const JobTiming& timing, SampleSink& sink, RunControl& control) {
  const std::vector<In::ControlCase> cases = control_cases_of(in);
  std::vector<ResolvedControlCase> resolved;
  for (const auto& c : cases) resolved.push_back(resolve_control_case(in, c));
  static const char* kColumns[][2] = {{"x", "m"},        {"y", "m"},           {"x_dot", "m/s"},  {"y_dot", "m/s"},
                                      {"x_nominal", "m"}, {"y_nominal", "m"},  {"dx", "m"},       {"dy", "m"},
                                      {"dx_dot", "m/s"},  {"dy_dot", "m/s"},   {"u_x", "m/s^2"},  {"u_y", "m/s^2"}};
  constexpr std::size_t kPerCase = std::size(kColumns);
  std::vector<ColumnInfo> columns;
  for (const auto& c : resolved) {
    for (const auto& [name, unit] : kColumns) columns.push_back({name + c.suffix, unit});
  }
  sink.on_columns(columns);

  const double duration = timing.duration_s > 0 ? timing.duration_s : longest_horizon(in);
  const std::size_t rows = static_cast<std::size_t>(std::floor(duration / timing.sample_interval_s + 1e-9)) + 1;
  std::vector<std::vector<double>> table(rows, std::vector<double>(columns.size(), NAN));
  std::vector<relative::ContinuousControlResult> results(cases.size());
  std::atomic<bool> cancelled{false};
  const auto run_case = [&](int k) {
    const ResolvedControlCase& c = resolved[static_cast<std::size_t>(k)];
    std::size_t next = 0;
    long steps = 0;
    results[static_cast<std::size_t>(k)] = relative::run_continuous_control(
        c.r_m, relative::kS1EarthMu_m3_s2, c.start, c.settings, [&](const relative::ControlSample& s) {
          if ((++steps % 64 == 0) && (cancelled || control.stop_requested())) {
            cancelled = true;
            return false;
          }
          while (next < rows && next * timing.sample_interval_s <= s.t_s + 1e-9) {
            if (std::abs(next * timing.sample_interval_s - s.t_s) < 0.5 * c.settings.step_s) {
              const Eigen::Vector4d d = s.flight - s.nominal;
              const double values[kPerCase] = {s.flight[0], s.flight[1], s.flight[2], s.flight[3], s.nominal[0], s.nominal[1],
                                               d[0],        d[1],        d[2],        d[3],        s.control[0], s.control[1]};
              std::copy(std::begin(values), std::end(values), table[next].begin() + static_cast<long>(k * kPerCase));
            }
            ++next;
          }
          return true;
        });
  };
  double total_runs = 0, runs_done = 0;
  for (const auto& c : cases) total_runs += std::max(0, c.control.navigation_runs);
  const double runs_share = total_runs > 0 ? 0.9 : 0.0;  // of the progress: the extra runs dominate
  if (!run_in_pairs(static_cast<int>(cases.size()), run_case, cancelled, control, 0.99 * (1 - runs_share))) {
    return {RunStatus::kCancelled, {}};
  }

  // Tables 4.10/4.11: the flights with navigation errors, a batch at a time over the threads.
  struct NavigationStatistics {
    relative::Statistics delta_v, energy;
  };
  std::vector<std::optional<NavigationStatistics>> navigation(cases.size());
  for (std::size_t k = 0; k < cases.size(); ++k) {
    const In::Control& ctl = cases[k].control;
    if (ctl.navigation_runs <= 0) continue;
    const ResolvedControlCase& c = resolved[k];
    std::vector<double> delta_v(static_cast<std::size_t>(ctl.navigation_runs)), energy(delta_v.size());
    constexpr int kBatch = 100;
    for (int begin = 0; begin < ctl.navigation_runs; begin += kBatch) {
      const int size = std::min(kBatch, ctl.navigation_runs - begin);
      control.parallel_for(size, [&](int j) {
        if (cancelled || control.stop_requested()) {
          cancelled = true;
          return;
        }
        relative::NormalSource noise(relative::run_seed(in.seed, static_cast<int>(k), begin + j));
        const auto draw = [&] {  // in ΔX order: (Δx', Δy', Δx, Δy)
          const double vx = ctl.sigma_velocity_m_s * noise.normal(), vy = ctl.sigma_velocity_m_s * noise.normal();
          const double x = ctl.sigma_position_m * noise.normal(), y = ctl.sigma_position_m * noise.normal();
          return Eigen::Vector4d(vx, vy, x, y);
        };
        const Eigen::Vector4d e0 = draw();
        const Eigen::Vector4d start = c.start + Eigen::Vector4d(e0[2], e0[3], e0[0], e0[1]);
        const relative::ContinuousControlResult r = relative::run_continuous_control(
            c.r_m, relative::kS1EarthMu_m3_s2, start, c.settings, {}, [&](int) { return draw(); });
        delta_v[static_cast<std::size_t>(begin + j)] = r.delta_v_m_s;
        energy[static_cast<std::size_t>(begin + j)] = r.energy_difference_proxy;
      });
      if (cancelled || control.stop_requested()) return {RunStatus::kCancelled, {}};
      runs_done += size;
      control.on_progress(0.99 * ((1 - runs_share) + runs_share * runs_done / total_runs));
    }
    const std::vector<bool> all(delta_v.size(), true);
    navigation[k] = NavigationStatistics{relative::statistics(delta_v, all), relative::statistics(energy, all)};
  }
  for (std::size_t j = 0; j < rows; ++j) sink.on_sample(j * timing.sample_interval_s, table[j]);
  control.on_progress(1.0);

  RunOutcome out;
  for (std::size_t k = 0; k < cases.size(); ++k) {
    const relative::ContinuousControlResult& r = results[k];
    const ResolvedControlCase& c = resolved[k];
    const std::string& l = c.suffix;
    const std::pair<const char*, double> deviations[] = {{"dx_dot", r.max_deviation[0]}, {"dy_dot", r.max_deviation[1]},
                                                         {"dx", r.max_deviation[2]},     {"dy", r.max_deviation[3]}};
    for (const auto& [name, value] : deviations) out.summary.push_back({std::string(name) + "_max" + l, value, name[2] == '_' ? "m/s" : "m"});
    out.summary.push_back({"u_x_max" + l, r.max_control[0], "m/s^2"});
    out.summary.push_back({"u_y_max" + l, r.max_control[1], "m/s^2"});
    const std::pair<const char*, double> terminal[] = {{"dx_dot", r.terminal_deviation[0]}, {"dy_dot", r.terminal_deviation[1]},
                                                       {"dx", r.terminal_deviation[2]},     {"dy", r.terminal_deviation[3]}};
    for (const auto& [name, value] : terminal) out.summary.push_back({std::string(name) + "_final" + l, value, name[2] == '_' ? "m/s" : "m"});
    out.summary.push_back({"delta_v" + l, r.delta_v_m_s, "m/s"});
    out.summary.push_back({"energy_difference_proxy" + l, r.energy_difference_proxy, "J/kg"});
    out.summary.push_back({"energy_difference" + l, r.energy_difference, "J/kg"});
    out.summary.push_back({"drag_accel" + l, c.settings.drag_m_s2, "m/s^2"});
    out.summary.push_back({"density" + l, c.density_kg_m3, "kg/m^3"});
    out.summary.push_back({"resolve_interval" + l, c.settings.resolve_interval_s, "s"});
    out.summary.push_back({"resolves" + l, static_cast<double>(r.resolves), ""});
    if (navigation[k]) {
      out.summary.push_back({"navigation_runs" + l, static_cast<double>(cases[k].control.navigation_runs), ""});
      out.summary.push_back({"delta_v_mean" + l, navigation[k]->delta_v.mean, "m/s"});
      out.summary.push_back({"delta_v_p95" + l, navigation[k]->delta_v.p95, "m/s"});
      out.summary.push_back({"energy_difference_proxy_mean" + l, navigation[k]->energy.mean, "J/kg"});
      out.summary.push_back({"energy_difference_proxy_p95" + l, navigation[k]->energy.p95, "J/kg"});
    }
  }
  return out;
}

// Chapter 3: every case by relative::run_impulse_maintenance on the job's time axis (NaN after a
// case ends); per case the totals and the first impulses in the summary.
std::vector<In::MaintenanceCase> maintenance_cases_of(const In& in) {
  return in.maintenance_cases.empty() ? std::vector<In::MaintenanceCase>{{}} : in.maintenance_cases;
}

constexpr std::size_t kImpulsesInSummary = 20;

RunOutcome run_impulse_maintenance(const In& in, const JobTiming& timing, SampleSink& sink, RunControl& control) {
  const std::vector<In::MaintenanceCase> cases = maintenance_cases_of(in);
  const orbit::ForceModel forces = forces_of(in, in.moon);
  const double mu = forces.mu();
  static const char* kColumns[][2] = {{"x", "m"}, {"y", "m"}, {"z", "m"}, {"distance", "m"}, {"deformation", "1"}, {"delta_v_used", "m/s"}};
  constexpr std::size_t kPerCase = std::size(kColumns);
  std::vector<ColumnInfo> columns;
  for (const auto& c : cases) {
    for (const auto& [name, unit] : kColumns) columns.push_back({name + (c.label.empty() ? "" : "_" + c.label), unit});
  }
  sink.on_columns(columns);
  const std::size_t rows = static_cast<std::size_t>(std::floor(timing.duration_s / timing.sample_interval_s + 1e-9)) + 1;
  std::vector<std::vector<double>> table(rows, std::vector<double>(columns.size(), NAN));
  std::vector<relative::MaintenanceResult> results(cases.size());
  std::vector<double> theta0(cases.size());
  std::atomic<bool> cancelled{false};
  // A case's target, designed start and correction settings.
  struct Setup {
    double theta0_deg;
    relative::TargetOrbit target;
    relative::RelativeState start;
    relative::CorrectionSettings settings;
  };
  const auto setup_of = [&](const In::MaintenanceCase& c) {
    In at = in;
    if (c.critical_argument) at.critical_argument = c.critical_argument;
    Setup u;
    u.theta0_deg = initial_arg_latitude_deg(at) + c.arg_latitude_offset_deg;
    u.target = target_of(at, u.theta0_deg);
    u.start = initial_state(at, relative::target_polar(u.target, mu), mu);
    u.start.rho_dot_m_s.y() += c.along_track_velocity_offset_m_s;
    relative::CorrectionSettings& s = u.settings;
    s.flight = flight_settings(in);
    s.points = c.maintenance.points;
    s.fixed_point = c.maintenance.point;
    s.max_impulses = c.maintenance.max_impulses;
    s.budget_m_s = c.maintenance.budget_m_s;
    s.fixed_magnitude_m_s = c.maintenance.fixed_magnitude_m_s;
    s.keep_out_m = c.maintenance.keep_out_m;
    s.max_passive_s = c.maintenance.max_passive_s;
    s.region_trigger = c.maintenance.region_trigger;
    s.match_field_energy = c.maintenance.match_field_energy;
    s.duration_s = timing.duration_s;
    return u;
  };
  const auto run_case = [&](int k) {
    const Setup u = setup_of(cases[static_cast<std::size_t>(k)]);
    theta0[k] = u.theta0_deg;
    const relative::TargetOrbit& target = u.target;
    const relative::RelativeState& start = u.start;
    const relative::CorrectionSettings& s = u.settings;
    long calls = 0;
    results[static_cast<std::size_t>(k)] = relative::run_impulse_maintenance(
        forces, target, start, s, timing.sample_interval_s, [&](const relative::PassiveSample& p) {
          if ((++calls % 16 == 0) && (cancelled || control.stop_requested())) {
            cancelled = true;
            return false;
          }
          const std::size_t row = static_cast<std::size_t>(std::llround(p.t_s / timing.sample_interval_s));
          if (row >= rows) return true;
          const double values[kPerCase] = {p.relative.rho_m.x(), p.relative.rho_m.y(), p.relative.rho_m.z(), p.distance_m, p.deformation, 0};
          std::copy(std::begin(values), std::end(values), table[row].begin() + static_cast<long>(k * kPerCase));
          return true;
        });
    // The ΔV used by each sample's time (a sample reaches the callback before the revolution's
    // impulse is chosen).
    const auto& corrections = results[static_cast<std::size_t>(k)].corrections;
    for (std::size_t row = 0; row < rows; ++row) {
      double total = 0;
      for (const auto& corr : corrections) {
        if (corr.t_s <= row * timing.sample_interval_s + 1e-9) total += corr.delta_v_m_s.norm();
      }
      double& cell = table[row][k * kPerCase + kPerCase - 1];
      if (!std::isnan(cell)) cell = total;
    }
  };
  double total_runs = 0, runs_done = 0;
  for (const auto& c : cases) total_runs += std::max(0, c.maintenance.runs);
  const double runs_share = total_runs > 0 ? 0.9 : 0.0;  // of the progress: the extra runs dominate
  if (!run_in_pairs(static_cast<int>(cases.size()), run_case, cancelled, control, 0.99 * (1 - runs_share))) {
    return {RunStatus::kCancelled, {}};
  }

  // Section 3.2 (figs 3.19-3.22): missions with errors in the start, theta_0 and every impulse.
  struct MissionStatistics {
    relative::Statistics mission_days, impulses, mean_delta_v, mean_t_star_hours, total_delta_v, final_rho_min, alpha;
    std::vector<double> mission_days_values;
  };
  std::vector<std::optional<MissionStatistics>> missions(cases.size());
  for (std::size_t k = 0; k < cases.size(); ++k) {
    const In::Maintenance& m = cases[k].maintenance;
    if (m.runs <= 0) continue;
    const Setup u = setup_of(cases[k]);
    std::vector<double> days(static_cast<std::size_t>(m.runs)), count(days.size()), mean_dv(days.size()), mean_t(days.size()),
        total_dv(days.size()), final_rho_min(days.size());
    std::vector<std::vector<double>> alphas(days.size());  // every impulse's angle to the vertical
    constexpr int kBatch = 20;
    for (int begin = 0; begin < m.runs; begin += kBatch) {
      const int size = std::min(kBatch, m.runs - begin);
      control.parallel_for(size, [&](int j) {
        if (cancelled || control.stop_requested()) {
          cancelled = true;
          return;
        }
        relative::NormalSource noise(relative::run_seed(in.seed, static_cast<int>(k), begin + j));
        relative::TargetOrbit target = u.target;
        relative::RelativeState start = u.start;
        start.rho_m.x() += m.sigma_position_m * noise.normal();
        start.rho_m.y() += m.sigma_position_m * noise.normal();
        start.rho_dot_m_s.x() += m.sigma_velocity_m_s * noise.normal();
        start.rho_dot_m_s.y() += m.sigma_velocity_m_s * noise.normal();
        target.arg_latitude_rad += m.sigma_theta0_deg * kDegToRad * noise.normal();
        relative::CorrectionSettings s = u.settings;
        s.execution_error = [&] {
          const double ex = m.sigma_impulse_m_s * noise.normal();
          return Vector3d(ex, m.sigma_impulse_m_s * noise.normal(), 0);
        };
        const relative::MaintenanceResult r = relative::run_impulse_maintenance(forces, target, start, s);
        const std::size_t i = static_cast<std::size_t>(begin + j);
        const double n = static_cast<double>(r.corrections.size());
        days[i] = r.duration_s / kDay;
        count[i] = n;
        mean_dv[i] = n > 0 ? r.total_delta_v_m_s / n : 0;
        mean_t[i] = n > 0 ? r.total_t_star_s / n / 3600 : 0;
        total_dv[i] = r.total_delta_v_m_s;
        final_rho_min[i] = n > 0 ? r.corrections.back().sizes_after.rho_min_m : r.nominal.rho_min_m;
        for (const relative::Correction& c : r.corrections) alphas[i].push_back(c.alpha_rad * kRadToDeg);
      });
      if (cancelled || control.stop_requested()) return {RunStatus::kCancelled, {}};
      runs_done += size;
      control.on_progress(0.99 * ((1 - runs_share) + runs_share * runs_done / total_runs));
    }
    const std::vector<bool> all(days.size(), true);
    std::vector<double> every_alpha;  // F(α) of figs 3.7/3.8: over all impulses of all missions
    for (const auto& a : alphas) every_alpha.insert(every_alpha.end(), a.begin(), a.end());
    if (every_alpha.empty()) every_alpha.push_back(0);
    missions[k] = MissionStatistics{relative::statistics(days, all), relative::statistics(count, all),
                                    relative::statistics(mean_dv, all), relative::statistics(mean_t, all),
                                    relative::statistics(total_dv, all), relative::statistics(final_rho_min, all),
                                    relative::statistics(every_alpha, std::vector<bool>(every_alpha.size(), true)), days};
  }
  // The time axis ends with the longest-running case (a mission may end long before duration_s).
  std::size_t used_rows = 0;
  for (std::size_t j = 0; j < rows; ++j) {
    if (std::any_of(table[j].begin(), table[j].end(), [](double v) { return !std::isnan(v); })) used_rows = j + 1;
  }
  for (std::size_t j = 0; j < used_rows; ++j) sink.on_sample(j * timing.sample_interval_s, table[j]);
  control.on_progress(1.0);

  RunOutcome out;
  for (std::size_t k = 0; k < cases.size(); ++k) {
    const relative::MaintenanceResult& r = results[k];
    const std::string l = cases[k].label.empty() ? "" : "_" + cases[k].label;
    out.summary.push_back({"theta0" + l, theta0[k], "deg"});
    out.summary.push_back({"impulses" + l, static_cast<double>(r.corrections.size()), ""});
    out.summary.push_back({"delta_v_total" + l, r.total_delta_v_m_s, "m/s"});
    out.summary.push_back({"t_star_initial" + l, r.initial_t_star_s / kDay, "days"});
    out.summary.push_back({"t_star_total" + l, r.total_t_star_s / kDay, "days"});
    out.summary.push_back({"mission_time" + l, r.duration_s / kDay, "days"});
    // 0 mission time, 1 impulse count, 2 budget, 3 keep-out sphere, 4 no osculating trajectory.
    out.summary.push_back({"ended_by" + l, static_cast<double>(r.end), ""});
    out.summary.push_back({"rho_max_nominal" + l, r.nominal.rho_max_m, "m"});
    out.summary.push_back({"rho_min_nominal" + l, r.nominal.rho_min_m, "m"});
    if (missions[k]) {
      const MissionStatistics& st = *missions[k];
      out.summary.push_back({"runs" + l, static_cast<double>(cases[k].maintenance.runs), ""});
      const std::tuple<const char*, const relative::Statistics*, const char*> rows[] = {
          {"mission_days", &st.mission_days, "days"}, {"impulses", &st.impulses, ""},
          {"mean_delta_v", &st.mean_delta_v, "m/s"}, {"mean_t_star", &st.mean_t_star_hours, "h"},
          {"total_delta_v", &st.total_delta_v, "m/s"}, {"final_rho_min", &st.final_rho_min, "m"},
          {"alpha", &st.alpha, "deg"}};
      for (const auto& [name, q, unit] : rows) {
        for (const auto& [suffix, value] : {std::pair{"_p05", q->p05}, {"_median", q->p50}, {"_p95", q->p95}, {"_max", q->maximum}}) {
          out.summary.push_back({std::string("runs_") + name + suffix + l, value, unit});
        }
      }
      // F(Σt*) of fig 3.19 at a few durations.
      for (double d : {20.0, 50.0, 95.0}) {
        const auto below = std::count_if(st.mission_days_values.begin(), st.mission_days_values.end(), [d](double v) { return v <= d; });
        out.summary.push_back({"runs_mission_cdf_" + number(d) + "d" + l, static_cast<double>(below) / st.mission_days_values.size(), ""});
      }
    }
    for (std::size_t j = 0; j < std::min(kImpulsesInSummary, r.corrections.size()); ++j) {
      const relative::Correction& c = r.corrections[j];
      const std::string p = "impulse" + std::to_string(j + 1) + "_";
      out.summary.push_back({p + "t" + l, c.t_s / kDay, "days"});
      out.summary.push_back({p + "t_star" + l, c.t_star_s / kDay, "days"});
      out.summary.push_back({p + "theta" + l, c.theta_rad * kRadToDeg, "deg"});
      out.summary.push_back({p + "delta_v" + l, c.delta_v_m_s.norm(), "m/s"});
      out.summary.push_back({p + "alpha" + l, c.alpha_rad * kRadToDeg, "deg"});
      out.summary.push_back({p + "rho_max_after" + l, c.sizes_after.rho_max_m, "m"});
      out.summary.push_back({p + "rho_min_after" + l, c.sizes_after.rho_min_m, "m"});
    }
  }
  return out;
}

// The modes whose samples are not indexed by time: duration_s caps each flight (`cap` says
// which), sample_interval_s must stay unset (`samples` says what they sample instead).
void validate_capped_sweep(const JobTiming& timing, const JobLimits& limits, const std::string& cap, const std::string& samples,
                           std::vector<FieldError>& errors) {
  if (!std::isfinite(timing.duration_s) || timing.duration_s <= 0 || timing.duration_s > limits.max_duration_s) {
    errors.push_back({"duration_s", "must be a positive number of seconds within the server limit: " + cap});
  }
  if (timing.sample_interval_s != 0) errors.push_back({"sample_interval_s", samples + ", not time; leave it unset"});
}

}  // namespace

std::vector<FieldError> validate_inspection_scenario(const In& in, const JobTiming& timing, const JobLimits& limits) {
  std::vector<FieldError> errors;
  const auto finite = [](double v) { return std::isfinite(v); };
  // A design table and a perturbation sweep take their altitudes (and eccentricities) from lists.
  const bool table = in.mode == In::Mode::kDesignTable || in.mode == In::Mode::kPerturbationSweep;
  if (!table && (!finite(in.perigee_altitude_km) || in.perigee_altitude_km < 100 || in.perigee_altitude_km > 100000)) {
    errors.push_back({"inspection.target.perigee_altitude_km", "must be in [100, 100000] km"});
  }
  if (!table && (!finite(in.eccentricity) || in.eccentricity < 0 || in.eccentricity >= 0.95)) {
    errors.push_back({"inspection.target.eccentricity", "must be in [0, 0.95)"});
  }
  if (!finite(in.inclination_deg) || in.inclination_deg < 0 || in.inclination_deg > 180) {
    errors.push_back({"inspection.target.inclination_deg", "must be in [0, 180] deg"});
  }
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
  const double step = in.step_s.value_or(kDefaultInspectionStep_s);
  if (in.step_s && !(*in.step_s > 0 && *in.step_s <= 600)) errors.push_back({"inspection.step_s", "must be in (0, 600] s"});
  if (in.threshold && !(*in.threshold > 0 && *in.threshold < 1)) errors.push_back({"inspection.threshold", "must be in (0, 1)"});

  switch (in.mode) {
    case In::Mode::kDesign:
    case In::Mode::kPassive:
      validate_timing(timing, limits, errors);
      break;
    case In::Mode::kThetaScan: {
      validate_capped_sweep(timing, limits, "the longest passive flight of each theta_0", "a theta scan samples theta_0", errors);
      if (!(finite(in.scan_step_deg) && in.scan_step_deg > 0) || !finite(in.scan_start_deg) || !finite(in.scan_end_deg) ||
          in.scan_end_deg < in.scan_start_deg) {
        errors.push_back({"inspection.scan_step_deg", "needs scan_start_deg <= scan_end_deg and a positive step"});
      } else if ((in.scan_end_deg - in.scan_start_deg) / in.scan_step_deg > 3600) {
        errors.push_back({"inspection.scan_step_deg", "gives more than 3600 scan points"});
      } else if (finite(timing.duration_s) && timing.duration_s > 0 &&
                 ((in.scan_end_deg - in.scan_start_deg) / in.scan_step_deg + 1) * timing.duration_s / step *
                         (in.scan_with_and_without_moon ? 2 : 1) > limits.max_integration_steps) {
        errors.push_back({"inspection.scan_step_deg", "the scan needs more integration steps than the server allows"});
      }
      break;
    }
    case In::Mode::kMonteCarlo: {
      validate_capped_sweep(timing, limits, "the longest passive flight of a trial", "a Monte Carlo job samples its trials", errors);
      if (in.cycles.empty()) errors.push_back({"inspection.cycles", "MODE_MONTE_CARLO needs at least one dispersion cycle"});
      if (in.runs < 1 || in.runs > 100000) errors.push_back({"inspection.runs", "must be in [1, 100000]"});
      if (in.first_run < 0 || in.first_run > 100000000) errors.push_back({"inspection.first_run", "must be in [0, 1e8]"});
      if (static_cast<double>(in.runs) * static_cast<double>(in.cycles.size()) > static_cast<double>(limits.max_samples)) {
        errors.push_back({"inspection.runs", "runs x cycles exceeds the server's sample limit"});
      }
      for (std::size_t k = 0; k < in.cycles.size(); ++k) {
        const In::Cycle& c = in.cycles[k];
        const std::string path = "inspection.cycles[" + std::to_string(k) + "]";
        for (const auto* v : {&c.sigma_position_m, &c.sigma_velocity_m_s}) {
          const bool shape = v->empty() || v->size() == 1 || v->size() == 3;
          const bool values = std::all_of(v->begin(), v->end(), [](double x) { return std::isfinite(x) && x >= 0 && x < 1e6; });
          if (!shape || !values) {
            errors.push_back({path + (v == &c.sigma_position_m ? ".sigma_position_m" : ".sigma_velocity_m_s"),
                              "1 or 3 non-negative standard deviations"});
          }
        }
        if (!(std::abs(c.r_position_position) < 1) || !(std::abs(c.r_position_velocity) < 1)) {
          errors.push_back({path, "correlation coefficients must lie in (-1, 1)"});
        } else {
          try {
            relative::dispersion_factor(dispersion_of(c));
          } catch (const std::invalid_argument& e) {
            errors.push_back({path, e.what()});
          }
        }
        if (!finite(c.sigma_theta0_deg) || c.sigma_theta0_deg < 0 || c.sigma_theta0_deg > 180) {
          errors.push_back({path + ".sigma_theta0_deg", "must be in [0, 180] deg"});
        }
      }
      // Each trial is bounded by the step limit; their number by the sample limit above.
      if (finite(timing.duration_s) && timing.duration_s > 0 && timing.duration_s / step > limits.max_integration_steps) {
        errors.push_back({"inspection.step_s", "a trial needs more integration steps than the server allows"});
      }
      break;
    }
    case In::Mode::kErrorSweep: {
      validate_capped_sweep(timing, limits, "the longest passive flight of each error", "an error sweep samples its errors", errors);
      if (in.sweep_errors.empty() || in.sweep_errors.size() > 10000) {
        errors.push_back({"inspection.sweep_errors", "list 1 to 10000 error values"});
      }
      const double bound = in.sweep_quantity == In::SweepQuantity::kTheta0 ? 360 : in.sweep_quantity == In::SweepQuantity::kYDot0 ? 100 : 1e5;
      for (double e : in.sweep_errors) {
        if (!finite(e) || std::abs(e) > bound) {
          errors.push_back({"inspection.sweep_errors", "values must be finite and within +-" + number(bound)});
          break;
        }
      }
      if (finite(timing.duration_s) && timing.duration_s > 0 && timing.duration_s / step > limits.max_integration_steps) {
        errors.push_back({"inspection.step_s", "a flight needs more integration steps than the server allows"});
      }
      break;
    }
    case In::Mode::kPerturbationSweep: {
      validate_capped_sweep(timing, limits, "the cap on each t*", "a perturbation sweep samples altitudes", errors);
      const auto& h = in.sweep_altitudes_km;
      if (h.empty() || h.size() > 1000) errors.push_back({"inspection.sweep_altitudes_km", "list 1 to 1000 altitudes"});
      for (std::size_t k = 0; k < h.size(); ++k) {
        if (!finite(h[k]) || h[k] < 150 || h[k] > 3000) {
          errors.push_back({"inspection.sweep_altitudes_km", "altitudes must be in [150, 3000] km"});
          break;
        }
        if (k > 0 && !(h[k] > h[k - 1])) {
          errors.push_back({"inspection.sweep_altitudes_km", "altitudes must increase"});
          break;
        }
      }
      if (in.sweep_x0_m.size() > 100) errors.push_back({"inspection.sweep_x0_m", "at most 100 sizes"});
      for (double x0 : in.sweep_x0_m) {
        if (!finite(x0) || x0 <= 0 || x0 > 1e6) {
          errors.push_back({"inspection.sweep_x0_m", "sizes must be in (0, 1000 km]"});
          break;
        }
      }
      if (in.ballistic_differences_m2_kg.size() > 100) errors.push_back({"inspection.ballistic_differences_m2_kg", "at most 100 values"});
      for (double d : in.ballistic_differences_m2_kg) {
        if (!finite(d) || d <= 0 || d > 1) {
          errors.push_back({"inspection.ballistic_differences_m2_kg", "values must be in (0, 1] m^2/kg"});
          break;
        }
      }
      if (!in.drag_density_kg_m3.empty() && in.drag_density_kg_m3.size() != h.size()) {
        errors.push_back({"inspection.drag_density_kg_m3", "give one density per altitude, or none for the exponential model"});
      }
      for (double rho : in.drag_density_kg_m3) {
        if (!finite(rho) || rho < 0 || rho > 1e-6) {
          errors.push_back({"inspection.drag_density_kg_m3", "densities must be in [0, 1e-6] kg/m^3"});
          break;
        }
      }
      if (finite(timing.duration_s) && timing.duration_s > 0 &&
          static_cast<double>(h.size()) * static_cast<double>(in.sweep_x0_m.size() + 2) * timing.duration_s / step >
              limits.max_integration_steps) {
        errors.push_back({"inspection.step_s", "the sweep needs more integration steps than the server allows"});
      }
      break;
    }
    case In::Mode::kDesignFamily:
    case In::Mode::kSizeScan: {
      const bool family = in.mode == In::Mode::kDesignFamily;
      if (family) {
        validate_timing(timing, limits, errors);
      } else if (timing.duration_s != 0 || timing.sample_interval_s != 0) {
        errors.push_back({"duration_s", "a size scan integrates one revolution per theta_0; leave duration_s and sample_interval_s unset"});
      }
      const auto& p = in.positions_m;
      if (p.size() % 3 != 0 || p.size() > 300) {
        errors.push_back({"inspection.positions_m", "list up to 100 starts as x, y, z triples (m)"});
      } else {
        for (std::size_t k = 0; k < p.size(); k += 3) {
          const Vector3d rho(p[k], p[k + 1], p[k + 2]);
          if (!rho.allFinite() || rho.norm() == 0 || rho.norm() > 1e6) {
            errors.push_back({"inspection.positions_m", "each start must be finite, non-zero and within 1000 km"});
            break;
          }
        }
      }
      if (in.velocity == In::Velocity::kGiven && !p.empty()) {
        errors.push_back({"inspection.velocity", "several starts need designed velocities (energy-matched or Hill)"});
      }
      if (!family && !(in.family_eccentricities.empty() && in.family_arg_latitudes_deg.empty())) {
        errors.push_back({"inspection.family_eccentricities", "a size scan takes theta_0 from its scan and e from the target"});
      }
      for (double e : in.family_eccentricities) {
        if (!finite(e) || e < 0 || e >= 0.95) {
          errors.push_back({"inspection.family_eccentricities", "values must be in [0, 0.95)"});
          break;
        }
      }
      for (double th : in.family_arg_latitudes_deg) {
        if (!finite(th) || std::abs(th) > 720) {
          errors.push_back({"inspection.family_arg_latitudes_deg", "values must be finite angles within +-720 deg"});
          break;
        }
      }
      const std::size_t members = std::max<std::size_t>(1, p.size() / 3) * std::max<std::size_t>(1, in.family_eccentricities.size()) *
                                  std::max<std::size_t>(1, in.family_arg_latitudes_deg.size());
      if (members > 100) errors.push_back({"inspection.positions_m", "at most 100 members (starts x eccentricities x theta_0)"});
      if (family && finite(timing.duration_s) && timing.duration_s > 0 &&
          static_cast<double>(members) * timing.duration_s / std::min(step, 10.0) > limits.max_integration_steps) {
        errors.push_back({"inspection.step_s", "the family needs more integration steps than the server allows"});
      }
      if (!family) {
        if (!(finite(in.scan_step_deg) && in.scan_step_deg > 0) || !finite(in.scan_start_deg) || !finite(in.scan_end_deg) ||
            in.scan_end_deg < in.scan_start_deg || (in.scan_end_deg - in.scan_start_deg) / in.scan_step_deg > 3600) {
          errors.push_back({"inspection.scan_step_deg", "needs scan_start_deg <= scan_end_deg, a positive step and at most 3600 points"});
        }
      }
      break;
    }
    case In::Mode::kContinuousControl: {
      if (!finite(timing.sample_interval_s) || timing.sample_interval_s <= 0) {
        errors.push_back({"sample_interval_s", "must be a positive number of seconds"});
      }
      if (!finite(timing.duration_s) || timing.duration_s < 0 || timing.duration_s > limits.max_duration_s) {
        errors.push_back({"duration_s", "0 (the longest horizon) or a positive number of seconds within the server limit"});
      }
      if (in.eccentricity != 0) errors.push_back({"inspection.target.eccentricity", "(1.3) needs a circular target"});
      if (in.control_cases.size() > 50) errors.push_back({"inspection.control_cases", "at most 50 cases"});
      const auto cases = control_cases_of(in);
      double steps = 0;
      for (std::size_t k = 0; k < cases.size(); ++k) {
        const In::ControlCase& c = cases[k];
        const bool single = cases.size() == 1 && c.label.empty();
        const std::string path = single ? "inspection" : "inspection.control_cases[" + std::to_string(k) + "]";
        const In::Control& ctl = c.control;
        validate_case_label(cases, k, path, errors);
        if (c.perigee_altitude_km && !(*c.perigee_altitude_km >= 150 && *c.perigee_altitude_km <= 3000)) {
          errors.push_back({path + ".perigee_altitude_km", "must be in [150, 3000] km"});
        }
        if (c.x0_m && !(std::abs(*c.x0_m) > 0 && std::abs(*c.x0_m) <= 1e5)) errors.push_back({path + ".x0_m", "must be non-zero and within 100 km"});
        if (!(ctl.horizon_s > 0 && ctl.horizon_s <= 10 * 86400.0)) errors.push_back({path + ".control.horizon_s", "must be in (0, 10 days]"});
        if (!(ctl.step_s > 0 && ctl.step_s <= 60)) errors.push_back({path + ".control.step_s", "must be in (0, 60] s"});
        if (ctl.resolve_count && (*ctl.resolve_count < 1 || *ctl.resolve_count > 1000000)) {
          errors.push_back({path + ".control.resolve_count", "must be in [1, 1e6]"});
        }
        if (!(ctl.resolve_interval_s > 0)) errors.push_back({path + ".control.resolve_interval_s", "must be positive"});
        if (!(ctl.terminal_weight > 0 && ctl.terminal_weight < 1e12)) errors.push_back({path + ".control.terminal_weight", "must be in (0, 1e12)"});
        if (!(ctl.velocity_weight > 0 && ctl.velocity_weight < 1e12)) errors.push_back({path + ".control.velocity_weight", "must be in (0, 1e12)"});
        if (!(ctl.ballistic_difference_m2_kg >= 0 && ctl.ballistic_difference_m2_kg <= 1)) {
          errors.push_back({path + ".control.ballistic_difference_m2_kg", "must be in [0, 1] m^2/kg"});
        }
        if (ctl.density_kg_m3 && !(*ctl.density_kg_m3 >= 0 && *ctl.density_kg_m3 <= 1e-6)) {
          errors.push_back({path + ".control.density_kg_m3", "must be in [0, 1e-6] kg/m^3"});
        }
        if (!ctl.thruster.empty() && !relative::find_thruster(ctl.thruster)) {
          std::string names;
          for (const auto& t : relative::thruster_catalogue()) names += (names.empty() ? "" : ", ") + std::string(t.name);
          errors.push_back({path + ".control.thruster", "unknown thruster; Table 4.13 lists " + names});
        }
        if (ctl.navigation_runs < 0 || ctl.navigation_runs > 100000) errors.push_back({path + ".control.navigation_runs", "must be in [0, 100000]"});
        if (!(ctl.sigma_position_m >= 0 && ctl.sigma_position_m < 1e5) || !(ctl.sigma_velocity_m_s >= 0 && ctl.sigma_velocity_m_s < 100)) {
          errors.push_back({path + ".control.sigma_position_m", "standard deviations must be in [0, 100 km) and [0, 100 m/s)"});
        }
        if (ctl.max_accel_m_s2 && !(*ctl.max_accel_m_s2 > 0 && *ctl.max_accel_m_s2 < 1)) {
          errors.push_back({path + ".control.max_accel_m_s2", "must be in (0, 1) m/s^2"});
        }
        if (finite(ctl.horizon_s) && ctl.horizon_s > 0 && ctl.step_s > 0) {
          const double n_steps = ctl.horizon_s / ctl.step_s;
          const double interval = ctl.resolve_count ? ctl.horizon_s / *ctl.resolve_count : ctl.resolve_interval_s;
          const double resolves = interval > 0 ? std::max(1.0, ctl.horizon_s / interval) : 1;
          // SDRE integrates a prediction and the Riccati equation to t_k at every re-solve.
          steps += (1 + std::max(0, ctl.navigation_runs)) *
                   (ctl.law == relative::ControlLaw::kSdre && !ctl.uncontrolled ? n_steps + resolves * n_steps : 2 * n_steps);
        }
      }
      if (steps > limits.max_integration_steps) errors.push_back({"inspection.control", "the cases need more integration steps than the server allows"});
      if (finite(timing.sample_interval_s) && timing.sample_interval_s > 0 &&
          (timing.duration_s > 0 ? timing.duration_s : longest_horizon(in)) / timing.sample_interval_s > limits.max_samples) {
        errors.push_back({"sample_interval_s", "gives more samples than the server stores"});
      }
      break;
    }
    case In::Mode::kImpulseMaintenance: {
      validate_timing(timing, limits, errors);
      const bool at_critical = std::any_of(in.maintenance_cases.begin(), in.maintenance_cases.end(), [](const In::MaintenanceCase& c) {
        return c.maintenance.points == relative::CorrectionPoints::kCriticalArguments;
      }) || in.maintenance_cases.empty();
      if (at_critical && relative::critical_arguments_of_latitude(in.inclination_deg * kDegToRad).size() != 4) {
        errors.push_back({"inspection.target.inclination_deg", "the corrections happen at the theta_0* of (2.12): i must be in [35.26, 144.74] deg"});
      }
      if (in.maintenance_cases.size() > 20) errors.push_back({"inspection.maintenance_cases", "at most 20 cases"});
      const auto cases = maintenance_cases_of(in);
      for (std::size_t k = 0; k < cases.size(); ++k) {
        const In::MaintenanceCase& c = cases[k];
        const bool single = cases.size() == 1 && c.label.empty();
        const std::string path = single ? "inspection.maintenance" : "inspection.maintenance_cases[" + std::to_string(k) + "]";
        validate_case_label(cases, k, path, errors);
        const In::Maintenance& m = c.maintenance;
        if (m.points == relative::CorrectionPoints::kCriticalArguments) {
          if (m.point && (*m.point < 1 || *m.point > 4)) errors.push_back({path + ".point", "must be 1, 2, 3 or 4 (theta_0*_k)"});
        } else if (m.point && (*m.point < 1 || *m.point > 2)) {
          errors.push_back({path + ".point", "must be 1 or 2 (A/B or C/D of fig 3.5)"});
        }
        if (m.max_impulses < 1 || m.max_impulses > 100000) errors.push_back({path + ".max_impulses", "must be in [1, 100000]"});
        if (!(m.budget_m_s > 0)) errors.push_back({path + ".budget_m_s", "must be positive"});
        if (m.fixed_magnitude_m_s && !(*m.fixed_magnitude_m_s > 0 && *m.fixed_magnitude_m_s < 100)) {
          errors.push_back({path + ".fixed_magnitude_m_s", "must be in (0, 100) m/s"});
        }
        if (!(m.keep_out_m >= 0 && m.keep_out_m < 1e6)) errors.push_back({path + ".keep_out_m", "must be in [0, 1000 km)"});
        if (m.max_passive_s && !(*m.max_passive_s > 0)) errors.push_back({path + ".max_passive_s", "must be positive"});
        if (m.runs < 0 || m.runs > 100000) errors.push_back({path + ".runs", "must be in [0, 100000]"});
        for (const auto& [v, name] : {std::pair{m.sigma_position_m, ".sigma_position_m"}, {m.sigma_velocity_m_s, ".sigma_velocity_m_s"},
                                      {m.sigma_theta0_deg, ".sigma_theta0_deg"}, {m.sigma_impulse_m_s, ".sigma_impulse_m_s"}}) {
          if (!(v >= 0 && v < 1e5)) errors.push_back({path + name, "must be a non-negative standard deviation"});
        }
        if (c.critical_argument && (*c.critical_argument < 1 || *c.critical_argument > 4)) {
          errors.push_back({path + ".critical_argument", "must be 1, 2, 3 or 4"});
        }
        if (!finite(c.arg_latitude_offset_deg) || std::abs(c.arg_latitude_offset_deg) > 360) {
          errors.push_back({path + ".arg_latitude_offset_deg", "must be within +-360 deg"});
        }
        if (!finite(c.along_track_velocity_offset_m_s) || std::abs(c.along_track_velocity_offset_m_s) > 100) {
          errors.push_back({path + ".along_track_velocity_offset_m_s", "must be within +-100 m/s"});
        }
      }
      if (finite(timing.duration_s) && timing.duration_s > 0 &&
          2 * timing.duration_s / step > limits.max_integration_steps) {  // per mission, as Monte Carlo trials
        errors.push_back({"inspection.step_s", "the cases need more integration steps than the server allows"});
      }
      break;
    }
    case In::Mode::kDesignTable:
      if (timing.duration_s != 0 || timing.sample_interval_s != 0) {
        errors.push_back({"duration_s", "a design table has no simulated time; leave duration_s and sample_interval_s unset"});
      }
      if (in.table_x0_m.empty() || in.table_perigee_altitudes_km.empty() || in.table_eccentricities.empty()) {
        errors.push_back({"inspection.table_x0_m", "a design table needs table_x0_m, table_perigee_altitudes_km and table_eccentricities"});
      }
      for (double x : in.table_x0_m) {
        if (!finite(x) || std::abs(x) > 1e6) errors.push_back({"inspection.table_x0_m", "values must be within +-1000 km"});
      }
      for (double h : in.table_perigee_altitudes_km) {
        if (!finite(h) || h < 100 || h > 100000) errors.push_back({"inspection.table_perigee_altitudes_km", "values must be in [100, 100000] km"});
      }
      for (double e : in.table_eccentricities) {
        if (!finite(e) || e < 0 || e >= 0.95) errors.push_back({"inspection.table_eccentricities", "values must be in [0, 0.95)"});
      }
      if (in.table_x0_m.size() * in.table_perigee_altitudes_km.size() * in.table_eccentricities.size() > 100000) {
        errors.push_back({"inspection.table_x0_m", "the table has more than 100000 cells"});
      }
      break;
  }
  if ((in.mode == In::Mode::kPassive || in.mode == In::Mode::kDesign) && finite(timing.duration_s) &&
      timing.duration_s > 0 && timing.duration_s / step > limits.max_integration_steps) {
    errors.push_back({"inspection.step_s", "gives more integration steps than the server allows"});
  }
  return errors;
}

RunOutcome run_inspection_scenario(const In& in, const JobTiming& timing, SampleSink& sink, RunControl& control) {
  if (!validate_inspection_scenario(in, timing, JobLimits::unbounded()).empty()) {
    throw std::invalid_argument("inspection scenario input is invalid");
  }
  switch (in.mode) {
    case In::Mode::kDesign: return run_design(in, timing, sink, control);
    case In::Mode::kPassive: return run_passive(in, timing, sink, control);
    case In::Mode::kThetaScan: return run_scan(in, timing, sink, control);
    case In::Mode::kDesignTable: return run_table(in, sink, control);
    case In::Mode::kMonteCarlo: return run_monte_carlo(in, timing, sink, control);
    case In::Mode::kErrorSweep: return run_error_sweep(in, timing, sink, control);
    case In::Mode::kPerturbationSweep: return run_perturbation_sweep(in, timing, sink, control);
    case In::Mode::kDesignFamily: return run_design_family(in, timing, sink, control);
    case In::Mode::kSizeScan: return run_size_scan(in, sink, control);
    case In::Mode::kContinuousControl: return run_continuous_control(in, timing, sink, control);
    case In::Mode::kImpulseMaintenance: return run_impulse_maintenance(in, timing, sink, control);
  }
  throw std::invalid_argument("unknown inspection mode");
}

}  // namespace orbitlab::scenario
