// Chapter 4: LQR / SDRE against drag on (1.3), every case by relative::run_continuous_control on
// the job's time grid (NaN after a shorter case's horizon), its columns and metrics suffixed with
// its label; Tables 4.10/4.11's flights with navigation errors, a batch of them per unit.
#include <cmath>
#include <memory>
#include <mutex>

#include "engine/environment/atmosphere.h"
#include "engine/relative/continuous_control.h"
#include "engine/relative/monte_carlo.h"
#include "engine/relative/perturbations.h"
#include "engine/scenario/inspection/modes.h"
#include "engine/scenario/validation.h"

namespace orbitlab::scenario::inspection {

namespace {

using Eigen::Vector3d;

constexpr int kNavigationRunsPerUnit = 100;
constexpr const char* kColumns[][2] = {{"x", "m"},        {"y", "m"},          {"x_dot", "m/s"}, {"y_dot", "m/s"},
                                       {"x_nominal", "m"}, {"y_nominal", "m"}, {"dx", "m"},      {"dy", "m"},
                                       {"dx_dot", "m/s"},  {"dy_dot", "m/s"},  {"u_x", "m/s^2"}, {"u_y", "m/s^2"}};
constexpr std::size_t kPerCase = std::size(kColumns);

// Each setting's range, written once.
constexpr Interval kHorizon_s{0, 10 * 86400.0, true, false};
constexpr Interval kStep_s{0, 60, true, false};
constexpr Interval kResolveCount{1, 1e6};
constexpr Interval kWeight{0, 1e12, true, true};
constexpr Interval kRiccatiRelTolerance{1e-12, 1e-6};
constexpr Interval kFlightRelTolerance{1e-14, 1e-8};
constexpr Interval kBallisticDifference_m2_kg{-1, 1};
constexpr Interval kDensity_kg_m3{0, 1e-6};
constexpr Interval kRuns{0, 100000};
constexpr Interval kSigmaPosition_m{0, 1e5, false, true};
constexpr Interval kSigmaVelocity_m_s{0, 100, false, true};
constexpr Interval kMaxAccel_m_s2{0, 1, true, true};

std::vector<In::ControlCase> control_cases_of(const In& in) {
  const auto& cases = std::get<In::ContinuousControl>(in.mode).cases;
  return cases.empty() ? std::vector<In::ControlCase>{{}} : cases;
}

double longest_horizon(const In& in) {
  double horizon = 0;
  for (const In::ControlCase& c : control_cases_of(in)) horizon = std::max(horizon, c.control.horizon_s);
  return horizon;
}

struct ResolvedControlCase {
  std::string suffix;
  double r_m = 0, density_kg_m3 = 0;
  Eigen::Vector4d start;
  relative::ContinuousControlSettings settings;
};

// An LQR case's gain schedule, shared by its flight and all its navigation runs: computed by the
// first unit that needs it (units of one plan run on several workers), never at planning time
// (plans are built to validate and to route a job, where ~2 ms per case would show).
struct SharedSchedule {
  std::once_flag once;
  std::vector<Eigen::Matrix4d> gains;
};

ResolvedControlCase resolve_control_case(const In& in, const In::ControlCase& c) {
  const double mu = relative::kS1EarthMu_m3_s2;
  ResolvedControlCase out;
  out.suffix = c.label.empty() ? "" : "_" + c.label;
  out.r_m = relative::kS1EarthRadius_m + 1e3 * c.perigee_altitude_km.value_or(in.target.perigee_altitude_km);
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
  s.thrust_model = k.thrust_model;
  s.single_channel_gain = k.single_channel_gain;
  s.predict_from_estimate = k.predict_from_estimate;
  s.controlled = !k.uncontrolled;
  s.hold_control = !k.continuous_feedback;
  s.riccati_rel_tolerance = k.riccati_rel_tolerance;
  s.flight_rel_tolerance = k.flight_rel_tolerance;
  return out;
}

// Units 0 .. cases - 1: one case's flight; series = (its block of the table, rows x kPerCase,
// then its metrics). The units after: a batch of one case's navigation-error flights; series =
// (ΔV of each, the energy proxy of each).
class ContinuousControlPlan final : public UnitPlan {
 public:
  ContinuousControlPlan(const In& in, const JobTiming& timing)
      : in_(in),
        cases_(control_cases_of(in)),
        units_(cases_, [](const In::ControlCase& c) { return c.control.navigation_runs; }, kNavigationRunsPerUnit) {
    for (const auto& c : cases_) {
      resolved_.push_back(resolve_control_case(in, c));
      schedules_.push_back(std::make_unique<SharedSchedule>());
    }
    interval_s_ = timing.sample_interval_s;
    const double duration = timing.duration_s > 0 ? timing.duration_s : longest_horizon(in);
    rows_ = static_cast<std::size_t>(std::floor(duration / interval_s_ + 1e-9)) + 1;
  }
  int unit_count() const override { return units_.count(); }
  double unit_weight(int unit) const override { return units_.weight(unit); }
  void begin(SampleSink& sink) const override {
    std::vector<ColumnInfo> columns;
    for (std::size_t k = 0; k < cases_.size(); ++k) {
      const std::size_t first = columns.size();
      for (const auto& [name, unit] : kColumns) columns.push_back({name + resolved_[k].suffix, unit});
      assign_group(columns, first, cases_[k].label);
    }
    sink.on_columns(columns);
  }
  UnitOutput run_unit(int unit, const std::function<bool()>& stop) const override {
    return units_.is_case(unit) ? run_case(static_cast<std::size_t>(unit), stop) : run_navigation(units_.batch(unit), stop);
  }
  RunOutcome merge(const std::vector<UnitOutput>& outputs, SampleSink& sink) const override;

 private:
  UnitOutput run_case(std::size_t k, const std::function<bool()>& stop) const;
  UnitOutput run_navigation(const CaseUnits::Batch& batch, const std::function<bool()>& stop) const;
  void summarise_navigation(std::size_t k, const std::string& l, const std::vector<UnitOutput>& outputs,
                            std::vector<SummaryMetric>& summary) const;

  // LQR's schedule of case k, or nullptr (SDRE solves its own; an uncontrolled case has none).
  const std::vector<Eigen::Matrix4d>* lqr_schedule(std::size_t k) const {
    const ResolvedControlCase& c = resolved_[k];
    if (c.settings.law != relative::ControlLaw::kLqr || !c.settings.controlled) return nullptr;
    SharedSchedule& s = *schedules_[k];
    std::call_once(s.once, [&] { s.gains = relative::lqr_gain_schedule(c.r_m, relative::kS1EarthMu_m3_s2, c.settings); });
    return &s.gains;
  }

  In in_;
  std::vector<In::ControlCase> cases_;
  std::vector<ResolvedControlCase> resolved_;
  std::vector<std::unique_ptr<SharedSchedule>> schedules_;
  double interval_s_ = 0;
  CaseUnits units_;
  std::size_t rows_ = 0;
};

UnitOutput ContinuousControlPlan::run_case(std::size_t k, const std::function<bool()>& stop) const {
  const ResolvedControlCase& c = resolved_[k];
  std::vector<double> block(rows_ * kPerCase, NAN);
  std::size_t next = 0;
  long steps = 0;
  const relative::ContinuousControlResult r = relative::run_continuous_control(
      c.r_m, relative::kS1EarthMu_m3_s2, c.start, c.settings, [&](const relative::ControlSample& s) {
        if (++steps % 64 == 0 && stop()) return false;
        while (next < rows_ && next * interval_s_ <= s.t_s + 1e-9) {
          if (std::abs(next * interval_s_ - s.t_s) < 0.5 * c.settings.step_s) {
            const Eigen::Vector4d d = s.flight - s.nominal;
            const double values[kPerCase] = {s.flight[0], s.flight[1], s.flight[2], s.flight[3], s.nominal[0], s.nominal[1],
                                             d[0],        d[1],        d[2],        d[3],        s.control[0], s.control[1]};
            std::copy(std::begin(values), std::end(values), block.begin() + static_cast<long>(next * kPerCase));
          }
          ++next;
        }
        return true;
      },
      {}, lqr_schedule(k));
  UnitOutput out;
  out.series.push_back(std::move(block));
  out.series.push_back({r.max_deviation[0], r.max_deviation[1], r.max_deviation[2], r.max_deviation[3], r.max_control[0],
                        r.max_control[1], r.terminal_deviation[0], r.terminal_deviation[1], r.terminal_deviation[2],
                        r.terminal_deviation[3], r.delta_v_m_s, r.energy_difference_proxy, r.energy_difference,
                        static_cast<double>(r.resolves)});
  return out;
}

UnitOutput ContinuousControlPlan::run_navigation(const CaseUnits::Batch& batch, const std::function<bool()>& stop) const {
  const In::Control& ctl = cases_[batch.case_index].control;
  const ResolvedControlCase& c = resolved_[batch.case_index];
  std::vector<double> delta_v, energy;
  for (int j = batch.first; j < batch.first + batch.size && !stop(); ++j) {
    relative::NormalSource noise(relative::run_seed(in_.seed, static_cast<int>(batch.case_index), j));
    const auto draw = [&] {  // in ΔX order: (Δx', Δy', Δx, Δy)
      const double vx = ctl.sigma_velocity_m_s * noise.normal(), vy = ctl.sigma_velocity_m_s * noise.normal();
      const double x = ctl.sigma_position_m * noise.normal(), y = ctl.sigma_position_m * noise.normal();
      return Eigen::Vector4d(vx, vy, x, y);
    };
    using Errors = In::Control::NavigationErrors;
    const Eigen::Vector4d e0 = ctl.navigation_errors == Errors::kEstimatesOnly ? Eigen::Vector4d::Zero() : draw();
    const Eigen::Vector4d start = c.start + Eigen::Vector4d(e0[2], e0[3], e0[0], e0[1]);
    std::function<Eigen::Vector4d(int)> estimate_error;
    if (ctl.navigation_errors != Errors::kStartOnly) estimate_error = [&](int) { return draw(); };
    const relative::ContinuousControlResult r =
        relative::run_continuous_control(c.r_m, relative::kS1EarthMu_m3_s2, start, c.settings, {}, estimate_error,
                                         lqr_schedule(batch.case_index), ctl.nominal_from_design ? &c.start : nullptr);
    delta_v.push_back(r.delta_v_m_s);
    energy.push_back(r.energy_difference_proxy);
  }
  UnitOutput out;
  out.series = {std::move(delta_v), std::move(energy)};
  return out;
}

RunOutcome ContinuousControlPlan::merge(const std::vector<UnitOutput>& outputs, SampleSink& sink) const {
  std::vector<double> row;
  for (std::size_t j = 0; j < rows_; ++j) {
    case_table_row(outputs, cases_.size(), kPerCase, j, row);
    sink.on_sample(j * interval_s_, row);
  }
  RunOutcome out;
  for (std::size_t k = 0; k < cases_.size(); ++k) {
    const std::size_t first = out.summary.size();
    const std::vector<double>& m = outputs[k].series[1];
    const ResolvedControlCase& c = resolved_[k];
    const std::string& l = c.suffix;
    const std::pair<const char*, double> deviations[] = {{"dx_dot", m[0]}, {"dy_dot", m[1]}, {"dx", m[2]}, {"dy", m[3]}};
    for (const auto& [name, value] : deviations) out.summary.push_back({std::string(name) + "_max" + l, value, name[2] == '_' ? "m/s" : "m"});
    out.summary.push_back({"u_x_max" + l, m[4], "m/s^2"});
    out.summary.push_back({"u_y_max" + l, m[5], "m/s^2"});
    const std::pair<const char*, double> terminal[] = {{"dx_dot", m[6]}, {"dy_dot", m[7]}, {"dx", m[8]}, {"dy", m[9]}};
    for (const auto& [name, value] : terminal) out.summary.push_back({std::string(name) + "_final" + l, value, name[2] == '_' ? "m/s" : "m"});
    out.summary.push_back({"delta_v" + l, m[10], "m/s"});
    out.summary.push_back({"energy_difference_proxy" + l, m[11], "J/kg"});
    out.summary.push_back({"energy_difference" + l, m[12], "J/kg"});
    out.summary.push_back({"drag_accel" + l, c.settings.drag_m_s2, "m/s^2"});
    out.summary.push_back({"density" + l, c.density_kg_m3, "kg/m^3"});
    out.summary.push_back({"resolve_interval" + l, c.settings.resolve_interval_s, "s"});
    out.summary.push_back({"resolves" + l, m[13], ""});
    if (cases_[k].control.navigation_runs > 0) summarise_navigation(k, l, outputs, out.summary);
    assign_group(out.summary, first, cases_[k].label);
  }
  return out;
}

void ContinuousControlPlan::summarise_navigation(std::size_t k, const std::string& l, const std::vector<UnitOutput>& outputs,
                                                 std::vector<SummaryMetric>& summary) const {
  std::vector<double> delta_v, energy;
  for (const std::size_t unit : units_.batches_of(k)) {
    const UnitOutput& o = outputs[unit];
    delta_v.insert(delta_v.end(), o.series[0].begin(), o.series[0].end());
    energy.insert(energy.end(), o.series[1].begin(), o.series[1].end());
  }
  const std::vector<bool> all(delta_v.size(), true);
  const relative::Statistics dv = relative::statistics(delta_v, all), e = relative::statistics(energy, all);
  summary.push_back({"navigation_runs" + l, static_cast<double>(cases_[k].control.navigation_runs), ""});
  summary.push_back({"delta_v_mean" + l, dv.mean, "m/s"});
  summary.push_back({"delta_v_p95" + l, dv.p95, "m/s"});
  summary.push_back({"energy_difference_proxy_mean" + l, e.mean, "J/kg"});
  summary.push_back({"energy_difference_proxy_p95" + l, e.p95, "J/kg"});
}

}  // namespace

void validate_continuous_control(const In& in, const JobTiming& timing, const JobLimits& limits, Errors& errors) {
  const auto finite = [](double v) { return std::isfinite(v); };
  if (!finite(timing.sample_interval_s) || timing.sample_interval_s <= 0) {
    errors.push_back({"sample_interval_s", "must be a positive number of seconds"});
  }
  if (!finite(timing.duration_s) || timing.duration_s < 0 || timing.duration_s > limits.max_duration_s) {
    errors.push_back({"duration_s", "0 (the longest horizon) or a positive number of seconds within the server limit"});
  }
  if (in.target.eccentricity != 0) errors.push_back({"inspection.target.eccentricity", "(1.3) needs a circular target"});
  if (std::get<In::ContinuousControl>(in.mode).cases.size() > 50) {
    errors.push_back({"inspection.continuous_control.cases", "at most 50 cases"});
  }
  const auto cases = control_cases_of(in);
  double steps = 0;
  for (std::size_t k = 0; k < cases.size(); ++k) {
    const In::ControlCase& c = cases[k];
    const bool single = cases.size() == 1 && c.label.empty();
    const std::string path = single ? "inspection.continuous_control" : "inspection.continuous_control.cases[" + std::to_string(k) + "]";
    const In::Control& ctl = c.control;
    validate_case_label(cases, k, path, errors);
    require_in(errors, path + ".perigee_altitude_km", c.perigee_altitude_km, kCircularTargetAltitude_km, "km");
    if (c.x0_m) require(errors, path + ".x0_m", *c.x0_m != 0 && std::abs(*c.x0_m) <= 1e5, "must be non-zero and within 100 km");
    const std::string settings = path + ".control";
    require_in(errors, settings + ".horizon_s", ctl.horizon_s, kHorizon_s, "s");
    require_in(errors, settings + ".step_s", ctl.step_s, kStep_s, "s");
    if (ctl.resolve_count) require_in(errors, settings + ".resolve_count", *ctl.resolve_count, kResolveCount);
    require(errors, settings + ".resolve_interval_s", ctl.resolve_interval_s > 0, "must be positive");
    require_in(errors, settings + ".terminal_weight", ctl.terminal_weight, kWeight);
    require_in(errors, settings + ".velocity_weight", ctl.velocity_weight, kWeight);
    require_in(errors, settings + ".ballistic_difference_m2_kg", ctl.ballistic_difference_m2_kg, kBallisticDifference_m2_kg, "m^2/kg");
    require_in(errors, settings + ".density_kg_m3", ctl.density_kg_m3, kDensity_kg_m3, "kg/m^3");
    if (!ctl.thruster.empty() && !relative::find_thruster(ctl.thruster)) {
      std::string names;
      for (const auto& t : relative::thruster_catalogue()) names += (names.empty() ? "" : ", ") + std::string(t.name);
      errors.push_back({settings + ".thruster", "unknown thruster; Table 4.13 lists " + names});
    }
    require_in(errors, settings + ".navigation_runs", ctl.navigation_runs, kRuns);
    require_in(errors, settings + ".sigma_position_m", ctl.sigma_position_m, kSigmaPosition_m, "m");
    require_in(errors, settings + ".sigma_velocity_m_s", ctl.sigma_velocity_m_s, kSigmaVelocity_m_s, "m/s");
    require_in(errors, settings + ".max_accel_m_s2", ctl.max_accel_m_s2, kMaxAccel_m_s2, "m/s^2");
    require_in(errors, settings + ".riccati_rel_tolerance", ctl.riccati_rel_tolerance, kRiccatiRelTolerance);
    require_in(errors, settings + ".flight_rel_tolerance", ctl.flight_rel_tolerance, kFlightRelTolerance);
    const bool on_off = ctl.thrust_model != relative::ThrustModel::kThrottled && !ctl.uncontrolled;
    if (on_off && ctl.thruster.empty() && !(ctl.max_accel_m_s2 && *ctl.max_accel_m_s2 > 0)) {
      errors.push_back({settings + ".thrust_model", "an on/off thruster needs a thruster or a positive max_accel_m_s2 (its level)"});
    }
    if (ctl.flight_rel_tolerance && ctl.continuous_feedback) {
      errors.push_back({settings + ".flight_rel_tolerance", "continuous_feedback changes u at every step: the flight needs RK4 at step_s"});
    }
    if (finite(ctl.horizon_s) && ctl.horizon_s > 0 && ctl.step_s > 0) {
      const double n_steps = ctl.horizon_s / ctl.step_s;
      const double interval = ctl.resolve_count ? ctl.horizon_s / *ctl.resolve_count : ctl.resolve_interval_s;
      const double resolves = interval > 0 ? std::max(1.0, ctl.horizon_s / interval) : 1;
      // SDRE integrates a prediction and the Riccati equation to t_k at every re-solve.
      steps += (1 + std::max(0, ctl.navigation_runs)) *
               (ctl.law == relative::ControlLaw::kSdre && !ctl.uncontrolled && !ctl.riccati_rel_tolerance
                    ? n_steps + resolves * n_steps
                    : 2 * n_steps);
    }
  }
  if (steps > limits.max_integration_steps) errors.push_back({"inspection.continuous_control.control", "the cases need more integration steps than the server allows"});
  if (finite(timing.sample_interval_s) && timing.sample_interval_s > 0 &&
      (timing.duration_s > 0 ? timing.duration_s : longest_horizon(in)) / timing.sample_interval_s > limits.max_samples) {
    errors.push_back({"sample_interval_s", "gives more samples than the server stores"});
  }
}

std::unique_ptr<UnitPlan> plan_continuous_control(const In& in, const JobTiming& timing) {
  return std::make_unique<ContinuousControlPlan>(in, timing);
}

}  // namespace orbitlab::scenario::inspection
