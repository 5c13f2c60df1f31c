// Passive flight by (1.2) under J2 (and the Moon): the deformation and t* of one start
// (passive), and t* against the target's initial argument of latitude (theta scan: figs
// 2.14-2.16).
#include <cmath>

#include "engine/core/constants.h"
#include "engine/integrate/rk4.h"
#include "engine/scenario/inspection/modes.h"

namespace orbitlab::scenario::inspection {

using constants::kDegToRad;
using constants::kRadToDeg;

void validate_passive(const In& in, const JobTiming& timing, const JobLimits& limits, Errors& errors) {
  validate_timing(timing, limits, errors);
  validate_flight_steps(in, timing, limits, "gives more integration steps than the server allows", errors);
}

RunOutcome run_passive(const In& in, const JobTiming& timing, SampleSink& sink, RunControl& control) {
  const orbit::ForceModel forces = forces_of(in, in.flight.moon);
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
  // The nominal beside it on RK4 (at the flight's step when that is RK4 too, as always before).
  const double step = in.flight.integrator == In::Flight::Integrator::kRk4 ? flight_step_s(in) : kDefaultInspectionStep_s;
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
  // A flight still within (1.5) or its region at the end says only that t* is longer than the run.
  out.summary.push_back(capped_metric("t_star", (r.t_star_s ? *r.t_star_s : r.duration_s) / kDay_s, "days", !r.t_star_s));
  out.summary.push_back(flag_metric("t_star_reached", r.t_star_s.has_value()));
  out.summary.push_back(capped_metric("region_exit", (r.region_exit_s ? *r.region_exit_s : r.duration_s) / kDay_s, "days", !r.region_exit_s));
  out.summary.push_back(flag_metric("region_exit_reached", r.region_exit_s.has_value()));
  out.summary.push_back({"rho_max", r.nominal.rho_max_m, "m"});
  out.summary.push_back({"rho_min", r.nominal.rho_min_m, "m"});
  out.summary.push_back({"max_deformation", r.max_deformation, ""});
  const bool centre_drift = r.measure == relative::DeformationMeasure::kCentreDrift;
  out.summary.push_back({"deformation_measure", centre_drift ? 1.0 : 2.0, "", {}, {}, centre_drift ? "centre drift" : "revolution size"});
  return out;
}

void validate_theta_scan(const In& in, const JobTiming& timing, const JobLimits& limits, Errors& errors) {
  const auto& scan = std::get<In::ThetaScan>(in.mode);
  const double step = flight_cost_step_s(in);
  validate_capped_sweep(timing, limits, "the longest passive flight of each theta_0", "a theta scan samples theta_0", errors);
  if (validate_scan_range(scan, "inspection.theta_scan", errors) && std::isfinite(timing.duration_s) && timing.duration_s > 0 &&
      scan.points() * timing.duration_s / step * (scan.with_and_without_moon ? 2 : 1) > limits.max_integration_steps) {
    errors.push_back({"inspection.theta_scan.step_deg", "the scan needs more integration steps than the server allows"});
  }
}

namespace {

// A unit is one theta_0 (one or two flights of up to duration_s): row (t*, reached[, with the
// Moon: t*, reached]).
class ThetaScanPlan final : public UnitPlan {
 public:
  ThetaScanPlan(const In& in, const JobTiming& timing)
      : in_(in),
        scan_(std::get<In::ThetaScan>(in.mode)),
        cap_s_(timing.duration_s),
        both_(scan_.with_and_without_moon),
        forces_(forces_of(in, in.flight.moon && !both_)),
        with_moon_(both_ ? std::optional<orbit::ForceModel>(forces_of(in, true)) : std::nullopt),
        settings_(flight_settings(in)),
        points_(scan_.points()) {}
  int unit_count() const override { return points_; }
  void begin(SampleSink& sink) const override {
    sink.on_abscissa({"theta0", "deg"});
    std::vector<ColumnInfo> columns = {{"t_star", "days"}, {"t_star_reached", "1"}};
    if (both_) columns.insert(columns.end(), {{"t_star_moon", "days"}, {"t_star_moon_reached", "1"}});
    sink.on_columns(columns);
  }
  UnitOutput run_unit(int unit, const std::function<bool()>& stop) const override {
    const double theta0 = scan_.start_deg + unit * scan_.step_deg;
    const auto t_star = [&](const orbit::ForceModel& model) -> std::pair<double, bool> {
      const relative::TargetOrbit o = target_of(in_, theta0);
      const relative::TargetPolar p = relative::target_polar(o, model.mu());
      const relative::PassiveFlightResult r = relative::run_passive_flight(
          model, o, initial_state(in_, p, model.mu()), settings_, cap_s_, cap_s_, true,
          [&](const relative::PassiveSample&) { return !stop(); });
      return {(r.t_star_s ? *r.t_star_s : r.duration_s) / kDay_s, r.t_star_s.has_value()};
    };
    const auto [days, reached] = t_star(forces_);
    std::vector<double> row = {days, reached ? 1.0 : 0.0};
    if (both_) {
      const auto [moon_days, moon_reached] = t_star(*with_moon_);
      row.insert(row.end(), {moon_days, moon_reached ? 1.0 : 0.0});
    }
    UnitOutput out;
    out.rows.push_back({theta0, std::move(row)});
    return out;
  }
  RunOutcome merge(const std::vector<UnitOutput>& outputs, SampleSink&) const override {
    double best_theta = scan_.start_deg, best = -1;
    bool best_reached = true;
    for (const UnitOutput& o : outputs) {
      const UnitRow& row = o.rows.front();
      if (row.values[0] > best) {
        best = row.values[0];
        best_theta = row.abscissa;
        best_reached = row.values[1] != 0;
      }
    }
    RunOutcome out;
    out.summary.push_back({"best_theta0", best_theta, "deg"});
    out.summary.push_back(capped_metric("best_t_star", best, "days", !best_reached));
    const auto critical = relative::critical_arguments_of_latitude(in_.target.inclination_deg * kDegToRad);
    for (std::size_t k = 0; k < critical.size(); ++k) {
      out.summary.push_back({"theta0_star_" + std::to_string(k + 1), critical[k] * kRadToDeg, "deg"});
    }
    return out;
  }

 private:
  In in_;
  In::ThetaScan scan_;
  double cap_s_;
  bool both_;
  orbit::ForceModel forces_;
  std::optional<orbit::ForceModel> with_moon_;
  relative::PassiveFlightSettings settings_;
  int points_;
};

}  // namespace

std::unique_ptr<UnitPlan> plan_theta_scan(const In& in, const JobTiming& timing) {
  return std::make_unique<ThetaScanPlan>(in, timing);
}

}  // namespace orbitlab::scenario::inspection
