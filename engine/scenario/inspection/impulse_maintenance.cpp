// Chapter 3: single-impulse corrections. Every case by relative::run_impulse_maintenance on the
// job's time axis (NaN after a case ends), per case the totals and the first impulses in the
// summary; section 3.2's missions with errors (figs 3.19-3.22), a batch of them per unit.
#include <algorithm>
#include <cmath>

#include "engine/core/constants.h"
#include "engine/relative/impulse_correction.h"
#include "engine/scenario/inspection/modes.h"
#include "engine/scenario/validation.h"

namespace orbitlab::scenario::inspection {

namespace {

using constants::kDegToRad;
using constants::kRadToDeg;
using Eigen::Vector3d;

constexpr std::size_t kImpulsesInSummary = 20;
constexpr std::size_t kValuesPerImpulse = 7;
constexpr int kMissionsPerUnit = 20;
constexpr const char* kColumns[][2] = {{"x", "m"},        {"y", "m"},           {"z", "m"},
                                       {"distance", "m"}, {"deformation", "1"}, {"delta_v_used", "m/s"}};
constexpr std::size_t kPerCase = std::size(kColumns);
// Series of a mission batch: one value per mission each, then each mission's impulse angles.
enum MissionSeries { kDays, kImpulses, kMeanDeltaV, kMeanTStarHours, kTotalDeltaV, kFinalRhoMin, kAlphasFrom };

// Each setting's range, written once.
constexpr Interval kMaxImpulses{1, 100000};
constexpr Interval kMissions{0, 100000};
constexpr Interval kFixedMagnitude_m_s{0, 100, true, true};
constexpr Interval kKeepOut_m{0, 1e6, false, true};
constexpr Interval kSigma{0, 1e5, false, true};  // any of a mission's standard deviations
constexpr Interval kVelocityOffset_m_s{-100, 100};

std::vector<In::MaintenanceCase> maintenance_cases_of(const In& in) {
  const auto& cases = std::get<In::ImpulseMaintenance>(in.mode).cases;
  return cases.empty() ? std::vector<In::MaintenanceCase>{{}} : cases;
}

// A case's target, designed start and correction settings.
struct CaseSetup {
  double theta0_deg;
  relative::TargetOrbit target;
  relative::RelativeState start;
  relative::CorrectionSettings settings;
};

// Units 0 .. cases - 1: one case's mission; series = (its block of the table, rows x kPerCase;
// its totals; its first impulses). The units after: a batch of one case's missions with errors.
class ImpulseMaintenancePlan final : public UnitPlan {
 public:
  ImpulseMaintenancePlan(const In& in, const JobTiming& timing)
      : in_(in),
        timing_(timing),
        cases_(maintenance_cases_of(in)),
        forces_(forces_of(in, in.flight.moon)),
        units_(cases_, [](const In::MaintenanceCase& c) { return c.maintenance.runs; }, kMissionsPerUnit),
        rows_(static_cast<std::size_t>(std::floor(timing.duration_s / timing.sample_interval_s + 1e-9)) + 1) {}
  int unit_count() const override { return units_.count(); }
  double unit_weight(int unit) const override { return units_.weight(unit); }
  void begin(SampleSink& sink) const override {
    std::vector<ColumnInfo> columns;
    for (const auto& c : cases_) {
      const std::size_t first = columns.size();
      for (const auto& [name, unit] : kColumns) columns.push_back({name + (c.label.empty() ? "" : "_" + c.label), unit});
      assign_group(columns, first, c.label);
    }
    sink.on_columns(columns);
  }
  UnitOutput run_unit(int unit, const std::function<bool()>& stop) const override {
    return units_.is_case(unit) ? run_case(static_cast<std::size_t>(unit), stop) : run_missions(units_.batch(unit), stop);
  }
  RunOutcome merge(const std::vector<UnitOutput>& outputs, SampleSink& sink) const override;

 private:
  CaseSetup setup_of(const In::MaintenanceCase& c) const;
  UnitOutput run_case(std::size_t k, const std::function<bool()>& stop) const;
  UnitOutput run_missions(const CaseUnits::Batch& batch, const std::function<bool()>& stop) const;
  void summarise_missions(std::size_t k, const std::string& l, const std::vector<UnitOutput>& outputs,
                          std::vector<SummaryMetric>& summary) const;

  In in_;
  JobTiming timing_;
  std::vector<In::MaintenanceCase> cases_;
  orbit::ForceModel forces_;
  CaseUnits units_;
  std::size_t rows_;
};

CaseSetup ImpulseMaintenancePlan::setup_of(const In::MaintenanceCase& c) const {
  const double mu = forces_.mu();
  In at = in_;
  if (c.critical_argument) at.target.critical_argument = c.critical_argument;
  CaseSetup u;
  u.theta0_deg = initial_arg_latitude_deg(at) + c.arg_latitude_offset_deg;
  u.target = target_of(at, u.theta0_deg);
  u.start = initial_state(at, relative::target_polar(u.target, mu), mu);
  u.start.rho_dot_m_s.y() += c.along_track_velocity_offset_m_s;
  relative::CorrectionSettings& s = u.settings;
  s.flight = flight_settings(in_);
  s.points = c.maintenance.points;
  s.fixed_point = c.maintenance.point;
  s.max_impulses = c.maintenance.max_impulses;
  s.budget_m_s = c.maintenance.budget_m_s;
  s.fixed_magnitude_m_s = c.maintenance.fixed_magnitude_m_s;
  s.keep_out_m = c.maintenance.keep_out_m;
  s.max_passive_s = c.maintenance.max_passive_s;
  s.region_trigger = c.maintenance.region_trigger;
  s.match_field_energy = c.maintenance.match_field_energy;
  s.hill_drift_free = c.maintenance.hill_drift_free;
  if (c.maintenance.nominal_target_state) s.nominal_target_radius_m = relative::target_polar(u.target, mu).r_m;
  s.duration_s = timing_.duration_s;
  return u;
}

UnitOutput ImpulseMaintenancePlan::run_case(std::size_t k, const std::function<bool()>& stop) const {
  const CaseSetup u = setup_of(cases_[k]);
  const double interval = timing_.sample_interval_s;
  std::vector<double> block(rows_ * kPerCase, NAN);
  long calls = 0;
  const relative::MaintenanceResult r = relative::run_impulse_maintenance(
      forces_, u.target, u.start, u.settings, interval, [&](const relative::PassiveSample& p) {
        if (++calls % 16 == 0 && stop()) return false;
        const std::size_t row = static_cast<std::size_t>(std::llround(p.t_s / interval));
        if (row >= rows_) return true;
        const double values[kPerCase] = {p.relative.rho_m.x(), p.relative.rho_m.y(), p.relative.rho_m.z(), p.distance_m, p.deformation, 0};
        std::copy(std::begin(values), std::end(values), block.begin() + static_cast<long>(row * kPerCase));
        return true;
      });
  // The ΔV used by each sample's time (a sample reaches the callback before the revolution's
  // impulse is chosen).
  for (std::size_t row = 0; row < rows_; ++row) {
    double total = 0;
    for (const auto& corr : r.corrections) {
      if (corr.t_s <= row * interval + 1e-9) total += corr.delta_v_m_s.norm();
    }
    double& cell = block[row * kPerCase + kPerCase - 1];
    if (!std::isnan(cell)) cell = total;
  }
  UnitOutput out;
  out.series.push_back(std::move(block));
  out.series.push_back({u.theta0_deg, static_cast<double>(r.corrections.size()), r.total_delta_v_m_s, r.initial_t_star_s / kDay_s,
                        r.total_t_star_s / kDay_s, r.duration_s / kDay_s, static_cast<double>(r.end), r.nominal.rho_max_m,
                        r.nominal.rho_min_m});
  std::vector<double> impulses;
  for (std::size_t j = 0; j < std::min(kImpulsesInSummary, r.corrections.size()); ++j) {
    const relative::Correction& c = r.corrections[j];
    impulses.insert(impulses.end(), {c.t_s / kDay_s, c.t_star_s / kDay_s, c.theta_rad * kRadToDeg, c.delta_v_m_s.norm(),
                                     c.alpha_rad * kRadToDeg, c.sizes_after.rho_max_m, c.sizes_after.rho_min_m});
  }
  out.series.push_back(std::move(impulses));
  return out;
}

UnitOutput ImpulseMaintenancePlan::run_missions(const CaseUnits::Batch& batch, const std::function<bool()>& stop) const {
  const In::Maintenance& m = cases_[batch.case_index].maintenance;
  const CaseSetup u = setup_of(cases_[batch.case_index]);
  UnitOutput out;
  out.series.assign(kAlphasFrom, {});
  for (int j = batch.first; j < batch.first + batch.size && !stop(); ++j) {
    relative::NormalSource noise(relative::run_seed(in_.seed, static_cast<int>(batch.case_index), j));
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
    const relative::MaintenanceResult r = relative::run_impulse_maintenance(forces_, target, start, s);
    const double n = static_cast<double>(r.corrections.size());
    out.series[kDays].push_back(r.duration_s / kDay_s);
    out.series[kImpulses].push_back(n);
    out.series[kMeanDeltaV].push_back(n > 0 ? r.total_delta_v_m_s / n : 0);
    out.series[kMeanTStarHours].push_back(n > 0 ? r.total_t_star_s / n / 3600 : 0);
    out.series[kTotalDeltaV].push_back(r.total_delta_v_m_s);
    out.series[kFinalRhoMin].push_back(n > 0 ? r.corrections.back().sizes_after.rho_min_m : r.nominal.rho_min_m);
    std::vector<double> alphas;  // every impulse's angle to the vertical
    for (const relative::Correction& c : r.corrections) alphas.push_back(c.alpha_rad * kRadToDeg);
    out.series.push_back(std::move(alphas));
  }
  return out;
}

void ImpulseMaintenancePlan::summarise_missions(std::size_t k, const std::string& l, const std::vector<UnitOutput>& outputs,
                                                std::vector<SummaryMetric>& summary) const {
  std::vector<std::vector<double>> values(kAlphasFrom);
  std::vector<double> every_alpha;  // F(α) of figs 3.7/3.8: over all impulses of all missions
  for (const std::size_t unit : units_.batches_of(k)) {
    const UnitOutput& o = outputs[unit];
    for (int s = 0; s < kAlphasFrom; ++s) values[s].insert(values[s].end(), o.series[s].begin(), o.series[s].end());
    for (std::size_t a = kAlphasFrom; a < o.series.size(); ++a) every_alpha.insert(every_alpha.end(), o.series[a].begin(), o.series[a].end());
  }
  if (every_alpha.empty()) every_alpha.push_back(0);
  const std::vector<bool> all(values[kDays].size(), true);
  const relative::Statistics stats[] = {
      relative::statistics(values[kDays], all),          relative::statistics(values[kImpulses], all),
      relative::statistics(values[kMeanDeltaV], all),    relative::statistics(values[kMeanTStarHours], all),
      relative::statistics(values[kTotalDeltaV], all),   relative::statistics(values[kFinalRhoMin], all),
      relative::statistics(every_alpha, std::vector<bool>(every_alpha.size(), true))};
  summary.push_back({"runs" + l, static_cast<double>(cases_[k].maintenance.runs), ""});
  const std::pair<const char*, const char*> names[] = {{"mission_days", "days"}, {"impulses", ""},      {"mean_delta_v", "m/s"},
                                                       {"mean_t_star", "h"},     {"total_delta_v", "m/s"}, {"final_rho_min", "m"},
                                                       {"alpha", "deg"}};
  for (std::size_t q = 0; q < std::size(names); ++q) {
    const relative::Statistics& st = stats[q];
    for (const auto& [suffix, value] : {std::pair{"_p05", st.p05}, {"_median", st.p50}, {"_p95", st.p95}, {"_max", st.maximum}}) {
      summary.push_back({std::string("runs_") + names[q].first + suffix + l, value, names[q].second});
    }
  }
  // F(Σt*) of fig 3.19 at a few durations.
  add_distribution_points(summary, values[kDays], {20.0, 50.0, 95.0}, "runs_mission_cdf", l);
}

RunOutcome ImpulseMaintenancePlan::merge(const std::vector<UnitOutput>& outputs, SampleSink& sink) const {
  // The time axis ends with the longest-running case (a mission may end long before duration_s).
  std::size_t used_rows = 0;
  for (std::size_t j = 0; j < rows_; ++j) {
    for (std::size_t k = 0; k < cases_.size(); ++k) {
      const std::vector<double>& block = outputs[k].series[0];
      if (std::any_of(block.begin() + static_cast<long>(j * kPerCase), block.begin() + static_cast<long>((j + 1) * kPerCase),
                      [](double v) { return !std::isnan(v); })) {
        used_rows = j + 1;
      }
    }
  }
  std::vector<double> row;
  for (std::size_t j = 0; j < used_rows; ++j) {
    case_table_row(outputs, cases_.size(), kPerCase, j, row);
    sink.on_sample(j * timing_.sample_interval_s, row);
  }

  RunOutcome out;
  for (std::size_t k = 0; k < cases_.size(); ++k) {
    const std::size_t first = out.summary.size();
    const std::vector<double>& t = outputs[k].series[1];
    const std::string l = cases_[k].label.empty() ? "" : "_" + cases_[k].label;
    out.summary.push_back({"theta0" + l, t[0], "deg"});
    out.summary.push_back({"impulses" + l, t[1], ""});
    out.summary.push_back({"delta_v_total" + l, t[2], "m/s"});
    out.summary.push_back({"t_star_initial" + l, t[3], "days"});
    out.summary.push_back({"t_star_total" + l, t[4], "days"});
    out.summary.push_back({"mission_time" + l, t[5], "days"});
    // 0 mission time, 1 impulse count, 2 budget, 3 keep-out sphere, 4 no osculating trajectory.
    out.summary.push_back({"ended_by" + l, t[6], "", {}, {}, relative::to_string(static_cast<relative::MaintenanceEnd>(t[6]))});
    out.summary.push_back({"rho_max_nominal" + l, t[7], "m"});
    out.summary.push_back({"rho_min_nominal" + l, t[8], "m"});
    if (cases_[k].maintenance.runs > 0) summarise_missions(k, l, outputs, out.summary);
    const std::vector<double>& impulses = outputs[k].series[2];
    static const char* kImpulseNames[][2] = {{"t", "days"},       {"t_star", "days"},      {"theta", "deg"},        {"delta_v", "m/s"},
                                             {"alpha", "deg"},    {"rho_max_after", "m"}, {"rho_min_after", "m"}};
    for (std::size_t j = 0; j * kValuesPerImpulse < impulses.size(); ++j) {
      const std::string p = "impulse" + std::to_string(j + 1) + "_";
      for (std::size_t v = 0; v < kValuesPerImpulse; ++v) {
        out.summary.push_back({p + kImpulseNames[v][0] + l, impulses[j * kValuesPerImpulse + v], kImpulseNames[v][1], {}, {}, {},
                               std::string("impulse_") + kImpulseNames[v][0], static_cast<int>(j + 1)});
      }
    }
    assign_group(out.summary, first, cases_[k].label);
  }
  return out;
}

}  // namespace

void validate_impulse_maintenance(const In& in, const JobTiming& timing, const JobLimits& limits, Errors& errors) {
  const double step = flight_cost_step_s(in);
  validate_timing(timing, limits, errors);
  const auto& given = std::get<In::ImpulseMaintenance>(in.mode).cases;
  const bool at_critical = std::any_of(given.begin(), given.end(), [](const In::MaintenanceCase& c) {
    return c.maintenance.points == relative::CorrectionPoints::kCriticalArguments;
  }) || given.empty();
  if (at_critical && relative::critical_arguments_of_latitude(in.target.inclination_deg * kDegToRad).size() != 4) {
    errors.push_back({"inspection.target.inclination_deg", "the corrections happen at the theta_0* of (2.12): i must be in [35.26, 144.74] deg"});
  }
  if (given.size() > 20) errors.push_back({"inspection.impulse_maintenance.cases", "at most 20 cases"});
  const auto cases = maintenance_cases_of(in);
  for (std::size_t k = 0; k < cases.size(); ++k) {
    const In::MaintenanceCase& c = cases[k];
    const bool single = cases.size() == 1 && c.label.empty();
    const std::string path = single ? "inspection.impulse_maintenance" : "inspection.impulse_maintenance.cases[" + std::to_string(k) + "]";
    const std::string settings = path + ".maintenance";
    validate_case_label(cases, k, path, errors);
    const In::Maintenance& m = c.maintenance;
    if (m.points == relative::CorrectionPoints::kCriticalArguments) {
      if (m.point && (*m.point < 1 || *m.point > 4)) errors.push_back({settings + ".point", "must be 1, 2, 3 or 4 (theta_0*_k)"});
    } else if (m.point && (*m.point < 1 || *m.point > 2)) {
      errors.push_back({settings + ".point", "must be 1 or 2 (A/B or C/D of fig 3.5)"});
    }
    require_in(errors, settings + ".max_impulses", m.max_impulses, kMaxImpulses);
    require(errors, settings + ".budget_m_s", m.budget_m_s > 0, "must be positive");
    require_in(errors, settings + ".fixed_magnitude_m_s", m.fixed_magnitude_m_s, kFixedMagnitude_m_s, "m/s");
    require_in(errors, settings + ".keep_out_m", m.keep_out_m, kKeepOut_m, "m");
    require(errors, settings + ".max_passive_s", !m.max_passive_s || *m.max_passive_s > 0, "must be positive");
    require_in(errors, settings + ".runs", m.runs, kMissions);
    require(errors, settings + ".hill_drift_free", !(m.hill_drift_free && m.match_field_energy),
            "is another osculating trajectory than match_field_energy's: choose one");
    require(errors, settings + ".nominal_target_state", !m.nominal_target_state || in.target.eccentricity == 0,
            "needs a circular target (its nominal radius)");
    for (const auto& [v, name] : {std::pair{m.sigma_position_m, ".sigma_position_m"}, {m.sigma_velocity_m_s, ".sigma_velocity_m_s"},
                                  {m.sigma_theta0_deg, ".sigma_theta0_deg"}, {m.sigma_impulse_m_s, ".sigma_impulse_m_s"}}) {
      require_in(errors, settings + name, v, kSigma);
    }
    if (c.critical_argument && (*c.critical_argument < 1 || *c.critical_argument > 4)) {
      errors.push_back({path + ".critical_argument", "must be 1, 2, 3 or 4"});
    }
    require_angle(errors, path + ".arg_latitude_offset_deg", c.arg_latitude_offset_deg, 360);
    require_in(errors, path + ".along_track_velocity_offset_m_s", c.along_track_velocity_offset_m_s, kVelocityOffset_m_s, "m/s");
  }
  if (std::isfinite(timing.duration_s) && timing.duration_s > 0 &&
      2 * timing.duration_s / step > limits.max_integration_steps) {  // per mission, as Monte Carlo trials
    errors.push_back({"inspection.flight.step_s", "the cases need more integration steps than the server allows"});
  }
}

std::unique_ptr<UnitPlan> plan_impulse_maintenance(const In& in, const JobTiming& timing) {
  return std::make_unique<ImpulseMaintenancePlan>(in, timing);
}

}  // namespace orbitlab::scenario::inspection
