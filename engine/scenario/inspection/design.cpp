// The nominal trajectory by (1.1) and what is designed from it: one trajectory (design), several
// on one time axis (design family: figs 2.1, 2.5-2.7), their sizes against theta_0 (size scan:
// figs 2.8-2.11), and (2.8) against (2.9) over lists (design table: Tables 2.1/2.2).
#include <algorithm>
#include <cmath>

#include "engine/core/constants.h"
#include "engine/integrate/rk4.h"
#include "engine/scenario/inspection/modes.h"
#include "engine/scenario/validation.h"

namespace orbitlab::scenario::inspection {

namespace {

using Eigen::Vector3d;

double period_of(const relative::TargetOrbit& o, double mu) {
  const double a = (o.earth_radius_m + o.perigee_altitude_m) / (1 - o.eccentricity);
  return 2 * constants::kPi * std::sqrt(a * a * a / mu);
}

}  // namespace

void validate_design(const In& in, const JobTiming& timing, const JobLimits& limits, Errors& errors) {
  validate_timing(timing, limits, errors);
  validate_flight_steps(in, timing, limits, "gives more integration steps than the server allows", errors);
}

RunOutcome run_design(const In& in, const JobTiming& timing, SampleSink& sink, RunControl& control) {
  const double mu = relative::kS1EarthMu_m3_s2;
  const double theta0 = initial_arg_latitude_deg(in);
  const relative::TargetOrbit o = target_of(in, theta0);
  const relative::TargetPolar p = relative::target_polar(o, mu);
  const relative::RelativeState rel = initial_state(in, p, mu);
  const double period = period_of(o, mu);
  const double step = std::min(in.flight.step_s.value_or(1.0), 10.0);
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

namespace {

// The starts of a family or a size scan (`path` names their list).
void validate_starts(const In& in, const std::vector<double>& p, const std::string& path, Errors& errors) {
  if (p.size() % 3 != 0 || p.size() > 300) {
    errors.push_back({path, "list up to 100 starts as x, y, z triples (m)"});
  } else {
    for (std::size_t k = 0; k < p.size(); k += 3) {
      const Vector3d rho(p[k], p[k + 1], p[k + 2]);
      if (!rho.allFinite() || rho.norm() == 0 || rho.norm() > 1e6) {
        errors.push_back({path, "each start must be finite, non-zero and within 1000 km"});
        break;
      }
    }
  }
  if (in.start.velocity == In::Start::Velocity::kGiven && !p.empty()) {
    errors.push_back({"inspection.start.velocity", "several starts need designed velocities (energy-matched or Hill)"});
  }
}

}  // namespace

void validate_design_family(const In& in, const JobTiming& timing, const JobLimits& limits, Errors& errors) {
  const auto& family = std::get<In::DesignFamily>(in.mode);
  validate_timing(timing, limits, errors);
  validate_starts(in, family.positions_m, "inspection.design_family.positions_m", errors);
  require_each_in(errors, "inspection.design_family.eccentricities", family.eccentricities, ranges::kEccentricity);
  for (double th : family.arg_latitudes_deg) {
    if (!std::isfinite(th) || std::abs(th) > 720) {
      errors.push_back({"inspection.design_family.arg_latitudes_deg", "values must be finite angles within +-720 deg"});
      break;
    }
  }
  const std::size_t members = std::max<std::size_t>(1, family.positions_m.size() / 3) *
                              std::max<std::size_t>(1, family.eccentricities.size()) *
                              std::max<std::size_t>(1, family.arg_latitudes_deg.size());
  if (members > 100) {
    errors.push_back({"inspection.design_family.positions_m", "at most 100 members (starts x eccentricities x theta_0)"});
  }
  const double step = in.flight.step_s.value_or(kDefaultInspectionStep_s);
  if (std::isfinite(timing.duration_s) && timing.duration_s > 0 &&
      static_cast<double>(members) * timing.duration_s / std::min(step, 10.0) > limits.max_integration_steps) {
    errors.push_back({"inspection.flight.step_s", "the family needs more integration steps than the server allows"});
  }
}

void validate_size_scan(const In& in, const JobTiming& timing, const JobLimits&, Errors& errors) {
  const auto& scan = std::get<In::SizeScan>(in.mode);
  if (timing.duration_s != 0 || timing.sample_interval_s != 0) {
    errors.push_back({"duration_s", "a size scan integrates one revolution per theta_0; leave duration_s and sample_interval_s unset"});
  }
  validate_starts(in, scan.positions_m, "inspection.size_scan.positions_m", errors);
  validate_scan_range(scan, "inspection.size_scan", errors);
}

// Every combination of the listed eccentricities, theta_0 and starts (a dimension not listed
// takes the target's value and adds nothing to the names), each member's nominal trajectory by
// (1.1) on the job's time axis.
RunOutcome run_design_family(const In& in, const JobTiming& timing, SampleSink& sink, RunControl& control) {
  const double mu = relative::kS1EarthMu_m3_s2;
  struct Member {
    std::string label;
    relative::TargetPolar polar;
    relative::RelativeState start;
    double period_s;
  };
  const auto& family = std::get<In::DesignFamily>(in.mode);
  const std::vector<double> es = family.eccentricities.empty() ? std::vector<double>{in.target.eccentricity} : family.eccentricities;
  const std::vector<double> thetas =
      family.arg_latitudes_deg.empty() ? std::vector<double>{initial_arg_latitude_deg(in)} : family.arg_latitudes_deg;
  std::vector<Member> members;
  for (double e : es) {
    for (double theta0 : thetas) {
      for (const Vector3d& rho : starts_of(in, family.positions_m)) {
        In at = in;
        at.target.eccentricity = e;
        at.start.position_m = {rho.x(), rho.y(), rho.z()};
        const relative::TargetOrbit o = target_of(at, theta0);
        const relative::TargetPolar p = relative::target_polar(o, mu);
        std::string label = (family.eccentricities.empty() ? "" : "_e" + number(e)) +
                            (family.arg_latitudes_deg.empty() ? "" : "_theta0_" + number(theta0)) +
                            (family.positions_m.empty() ? "" : start_label(rho));
        members.push_back({label, p, initial_state(at, p, mu), period_of(o, mu)});
      }
    }
  }
  std::vector<ColumnInfo> columns;
  for (const Member& m : members) {
    const std::size_t first = columns.size();
    for (const char* axis : {"x", "y", "z"}) columns.push_back({axis + m.label, "m"});
    if (!m.label.empty()) assign_group(columns, first, m.label.substr(1));  // one member of the family
  }
  sink.on_columns(columns);
  std::vector<relative::CentralFieldState> states;
  for (const Member& m : members) states.push_back(relative::central_field_state(m.polar, m.start));
  const auto f = [mu](double, const relative::CentralFieldState& y) { return relative::central_field_derivative(y, mu); };
  const double step = std::min(in.flight.step_s.value_or(1.0), 10.0);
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
    const std::size_t first = out.summary.size();
    out.summary.push_back({"y_dot0" + m.label, m.start.rho_dot_m_s.y(), "m/s"});
    out.summary.push_back({"rho_max" + m.label, sizes.rho_max_m, "m"});
    out.summary.push_back({"rho_min" + m.label, sizes.rho_min_m, "m"});
    out.summary.push_back({"target_period" + m.label, m.period_s, "s"});
    if (!m.label.empty()) assign_group(out.summary, first, m.label.substr(1));
  }
  return out;
}

namespace {

// rho*max, rho*min of the nominal trajectory (one revolution by (1.1)) against theta_0, one pair
// of columns per start; a unit is a run of theta_0 points.
class SizeScanPlan final : public UnitPlan {
 public:
  explicit SizeScanPlan(const In& in)
      : in_(in), scan_(std::get<In::SizeScan>(in.mode)), starts_(starts_of(in, scan_.positions_m)), points_{scan_.points(), 8} {}
  int unit_count() const override { return points_.units(); }
  void begin(SampleSink& sink) const override {
    sink.on_abscissa({"theta0", "deg"});
    std::vector<ColumnInfo> columns;
    for (const char* name : {"rho_max", "rho_min"}) {
      for (const Vector3d& rho : starts_) columns.push_back({name + start_label(rho), "m"});
    }
    sink.on_columns(columns);
  }
  UnitOutput run_unit(int unit, const std::function<bool()>& stop) const override {
    const double mu = relative::kS1EarthMu_m3_s2;
    const double step = std::min(in_.flight.step_s.value_or(10.0), 10.0);
    UnitOutput out;
    for (int k = points_.first(unit); k < points_.first(unit) + points_.size(unit) && !stop(); ++k) {
      const double theta0 = scan_.start_deg + k * scan_.step_deg;
      const relative::TargetOrbit o = target_of(in_, theta0);
      const relative::TargetPolar p = relative::target_polar(o, mu);
      const double period = period_of(o, mu);
      std::vector<double> row(2 * starts_.size());
      for (std::size_t j = 0; j < starts_.size(); ++j) {
        In at = in_;
        at.start.position_m = {starts_[j].x(), starts_[j].y(), starts_[j].z()};
        const relative::NominalSizes sizes = relative::nominal_sizes(p, initial_state(at, p, mu), mu, period, step);
        row[j] = sizes.rho_max_m;
        row[starts_.size() + j] = sizes.rho_min_m;
      }
      out.rows.push_back({theta0, std::move(row)});
    }
    return out;
  }
  RunOutcome merge(const std::vector<UnitOutput>&, SampleSink&) const override { return {}; }

 private:
  In in_;
  In::SizeScan scan_;
  std::vector<Vector3d> starts_;
  UnitRanges points_;
};

// S1's tables: y0' by (2.8) and (2.9) and their difference, a row per x0, a block of columns per
// (e, altitude); the target at perigee (so r' = 0 on the eccentric rows). A unit is a run of x0.
class DesignTablePlan final : public UnitPlan {
 public:
  explicit DesignTablePlan(const In& in)
      : in_(in), table_(std::get<In::DesignTable>(in.mode)), rows_{static_cast<int>(table_.x0_m.size()), 16} {}
  int unit_count() const override { return rows_.units(); }
  void begin(SampleSink& sink) const override {
    sink.on_abscissa({"x0", "m"});
    std::vector<ColumnInfo> columns;
    for (double e : table_.eccentricities) {
      for (double h : table_.perigee_altitudes_km) {
        const std::string block = "h" + number(h) + "km_e" + number(e);
        const std::size_t first = columns.size();
        columns.push_back({"y_dot0_" + block, "m/s"});
        columns.push_back({"y_dot0_hill_" + block, "m/s"});
        columns.push_back({"delta_y_dot0_" + block, "m/s"});
        assign_group(columns, first, block);  // a block of Tables 2.1/2.2: one orbit
      }
    }
    sink.on_columns(columns);
  }
  UnitOutput run_unit(int unit, const std::function<bool()>& stop) const override {
    const double mu = relative::kS1EarthMu_m3_s2;
    UnitOutput out;
    for (int k = rows_.first(unit); k < rows_.first(unit) + rows_.size(unit) && !stop(); ++k) {
      const double x0 = table_.x0_m[static_cast<std::size_t>(k)];
      std::vector<double> row;
      for (double e : table_.eccentricities) {
        for (double h : table_.perigee_altitudes_km) {
          In at = in_;
          at.target.perigee_altitude_km = h;
          at.target.eccentricity = e;
          const relative::TargetPolar p = relative::target_polar(target_of(at, at.target.arg_perigee_deg), mu);
          const Vector3d rho(x0, 0, 0);
          const double energy = relative::energy_matched_velocity(p, rho, 0, mu).y();
          const double hill = relative::hill_velocity(p, rho).y();
          row.insert(row.end(), {energy, hill, std::abs(energy - hill)});
        }
      }
      out.rows.push_back({x0, std::move(row)});
    }
    return out;
  }
  RunOutcome merge(const std::vector<UnitOutput>&, SampleSink&) const override { return {}; }

 private:
  In in_;
  In::DesignTable table_;
  UnitRanges rows_;
};

}  // namespace

std::unique_ptr<UnitPlan> plan_size_scan(const In& in, const JobTiming&) { return std::make_unique<SizeScanPlan>(in); }

void validate_design_table(const In& in, const JobTiming& timing, const JobLimits&, Errors& errors) {
  const auto finite = [](double v) { return std::isfinite(v); };
  const auto& table = std::get<In::DesignTable>(in.mode);
  if (timing.duration_s != 0 || timing.sample_interval_s != 0) {
    errors.push_back({"duration_s", "a design table has no simulated time; leave duration_s and sample_interval_s unset"});
  }
  if (table.x0_m.empty() || table.perigee_altitudes_km.empty() || table.eccentricities.empty()) {
    errors.push_back({"inspection.design_table.x0_m", "a design table needs x0_m, perigee_altitudes_km and eccentricities"});
  }
  for (double x : table.x0_m) {
    if (!finite(x) || std::abs(x) > 1e6) errors.push_back({"inspection.design_table.x0_m", "values must be within +-1000 km"});
  }
  require_each_in(errors, "inspection.design_table.perigee_altitudes_km", table.perigee_altitudes_km, ranges::kPerigeeAltitude_km, "km");
  require_each_in(errors, "inspection.design_table.eccentricities", table.eccentricities, ranges::kEccentricity);
  if (table.x0_m.size() * table.perigee_altitudes_km.size() * table.eccentricities.size() > 100000) {
    errors.push_back({"inspection.design_table.x0_m", "the table has more than 100000 cells"});
  }
}

std::unique_ptr<UnitPlan> plan_design_table(const In& in, const JobTiming&) { return std::make_unique<DesignTablePlan>(in); }

}  // namespace orbitlab::scenario::inspection
