// Section 2.4: t* from dispersed starts (Monte Carlo, figs 2.20-2.27, Tables 2.3-2.7), and from
// the designed start with one error added (error sweep, figs 2.17-2.19).
#include <algorithm>
#include <cmath>
#include <limits>
#include <tuple>

#include "engine/core/constants.h"
#include "engine/scenario/inspection/modes.h"

namespace orbitlab::scenario::inspection {

namespace {

using constants::kDegToRad;
using constants::kRadToDeg;
using Eigen::Vector3d;

// The columns of one cycle: t*, reached, then the drawn errors.
constexpr int kColumnsPerCycle = 9;
// Trials per unit: a 30-day trial of RK4 at 10 s takes tens of milliseconds.
constexpr int kTrialsPerUnit = 8;

Vector3d three(const std::vector<double>& v) {
  if (v.empty()) return Vector3d::Zero();
  if (v.size() == 1) return Vector3d::Constant(v[0]);
  return Vector3d(v[0], v[1], v[2]);
}

relative::Dispersion dispersion_of(const In::MonteCarlo::Cycle& c) {
  relative::Dispersion d;
  d.sigma << three(c.sigma_position_m), three(c.sigma_velocity_m_s);
  d.correlation = relative::table_2_7_correlation(c.r_position_position, c.r_position_velocity);
  d.sigma_theta0_rad = c.sigma_theta0_deg * kDegToRad;
  return d;
}

std::string cycle_label(const In::MonteCarlo& mc, std::size_t k) {
  return mc.cycles[k].label.empty() ? "cycle" + std::to_string(k + 1) : mc.cycles[k].label;
}

// Per trial a row (the abscissa is the trial's index), per cycle its t*, whether (1.5) broke
// before the cap, and the drawn errors; per cycle the statistics in the summary. Trial j of a
// job equals trial 0 of the job with first_run = j.
class MonteCarloPlan final : public UnitPlan {
 public:
  MonteCarloPlan(const In& in, const JobTiming& timing)
      : mc_(std::get<In::MonteCarlo>(in.mode)), seed_(in.seed), cap_s_(timing.duration_s), setup_(in), trials_{mc_.runs, kTrialsPerUnit} {
    for (const auto& c : mc_.cycles) {
      dispersions_.push_back(dispersion_of(c));
      factors_.push_back(relative::dispersion_factor(dispersions_.back()));
    }
  }
  int unit_count() const override { return trials_.units(); }
  double unit_weight(int unit) const override { return trials_.size(unit); }
  void begin(SampleSink& sink) const override {
    sink.on_abscissa({"run", "1"});
    std::vector<ColumnInfo> columns;
    for (std::size_t k = 0; k < mc_.cycles.size(); ++k) {
      const std::string l = "_" + cycle_label(mc_, k);
      const std::size_t first = columns.size();
      for (ColumnInfo c : std::vector<ColumnInfo>{{"t_star", "days"}, {"t_star_reached", "1"}, {"dx0", "m"}, {"dy0", "m"},
                                                  {"dz0", "m"}, {"dx_dot0", "m/s"}, {"dy_dot0", "m/s"}, {"dz_dot0", "m/s"},
                                                  {"dtheta0", "deg"}}) {
        columns.push_back({c.name + l, c.unit});
      }
      assign_group(columns, first, cycle_label(mc_, k));
    }
    sink.on_columns(columns);
  }
  UnitOutput run_unit(int unit, const std::function<bool()>& stop) const override {
    UnitOutput out;
    for (int j = trials_.first(unit); j < trials_.first(unit) + trials_.size(unit) && !stop(); ++j) {
      std::vector<double> row;
      for (std::size_t k = 0; k < mc_.cycles.size(); ++k) {
        const relative::TrialOffset offset = relative::draw_offset(
            dispersions_[k], factors_[k], relative::run_seed(seed_, static_cast<int>(k), mc_.first_run + j));
        const relative::TrialResult r =
            relative::run_trial(setup_.forces, setup_.target, setup_.start, offset, setup_.settings, cap_s_, mc_.run_to_cap);
        row.insert(row.end(), {r.t_star_s / kDay_s, r.reached ? 1.0 : 0.0});
        for (int c = 0; c < 6; ++c) row.push_back(r.offset.state[c]);
        row.push_back(r.offset.theta0_rad * kRadToDeg);
      }
      out.rows.push_back({static_cast<double>(mc_.first_run + j), std::move(row)});
    }
    return out;
  }
  RunOutcome merge(const std::vector<UnitOutput>& outputs, SampleSink&) const override {
    RunOutcome out;
    add_initial_conditions(out.summary, setup_.theta0_deg, setup_.start, setup_.polar);
    for (std::size_t k = 0; k < mc_.cycles.size(); ++k) {
      std::vector<double> t_star;
      std::vector<bool> reached;
      for (const UnitOutput& o : outputs) {
        for (const UnitRow& row : o.rows) {
          t_star.push_back(row.values[k * kColumnsPerCycle]);
          reached.push_back(row.values[k * kColumnsPerCycle + 1] != 0);
        }
      }
      const std::size_t first = out.summary.size();
      summarise_cycle(cycle_label(mc_, k), t_star, reached, out.summary);
      assign_group(out.summary, first, cycle_label(mc_, k));
    }
    return out;
  }

 private:
  static void summarise_cycle(const std::string& label, const std::vector<double>& t_star, const std::vector<bool>& reached,
                              std::vector<SummaryMetric>& summary) {
    const relative::Statistics st = relative::statistics(t_star, reached);
    const std::string l = "_" + label;
    // A trial that never broke (1.5) holds the cap as its t*: a statistic that takes it in (the
    // mean, a quantile at or above the shortest capped t*) bounds the true one from below. The
    // standard deviation of such a sample is neither, and stays a number.
    double shortest_capped = std::numeric_limits<double>::infinity();
    for (std::size_t j = 0; j < t_star.size(); ++j) {
      if (!reached[j]) shortest_capped = std::min(shortest_capped, t_star[j]);
    }
    const bool any_capped = std::isfinite(shortest_capped);
    const auto bounded = [&](double v) { return v >= shortest_capped; };
    for (const auto& [name, value, capped] : std::vector<std::tuple<std::string, double, bool>>{
             {"t_star_mean", st.mean, any_capped}, {"t_star_sd", st.standard_deviation, false},
             {"t_star_min", st.minimum, bounded(st.minimum)}, {"t_star_p05", st.p05, bounded(st.p05)},
             {"t_star_p25", st.p25, bounded(st.p25)}, {"t_star_median", st.p50, bounded(st.p50)},
             {"t_star_p75", st.p75, bounded(st.p75)}, {"t_star_p95", st.p95, bounded(st.p95)},
             {"t_star_max", st.maximum, bounded(st.maximum)}}) {
      summary.push_back(capped_metric(name + l, value, "days", capped));
    }
    summary.push_back({"t_star_reached_fraction" + l, st.reached_fraction, ""});
    // The histogram of figs 2.20-2.23: 20 equal bins from 0 to the largest t*.
    const double width = st.maximum > 0 ? st.maximum / 20 : 1.0;
    std::vector<int> counts(20, 0);
    for (double t : t_star) ++counts[std::min<std::size_t>(19, static_cast<std::size_t>(t / width))];
    summary.push_back({"t_star_histogram_bin_width" + l, width, "days"});
    for (std::size_t b = 0; b < counts.size(); ++b) {
      summary.push_back({"t_star_histogram_" + std::to_string(b) + l, static_cast<double>(counts[b]), "", {}, {}, {},
                         "t_star_histogram", static_cast<int>(b)});
    }
    // The empirical distribution F(t*) of figs 2.24-2.27 at a few durations.
    add_distribution_points(summary, t_star, {0.25, 0.5, 1.0, 2.0, 5.0, 10.0}, "t_star_cdf", l);
  }

  In::MonteCarlo mc_;
  std::uint64_t seed_;
  double cap_s_;
  TrialSetup setup_;
  UnitRanges trials_;
  std::vector<relative::Dispersion> dispersions_;
  std::vector<Eigen::Matrix<double, 6, 6>> factors_;
};

// One flight per error value (a unit each): t* from the nominal start with that error added.
class ErrorSweepPlan final : public UnitPlan {
 public:
  ErrorSweepPlan(const In& in, const JobTiming& timing)
      : sweep_(std::get<In::ErrorSweep>(in.mode)), cap_s_(timing.duration_s), setup_(in) {}
  int unit_count() const override { return static_cast<int>(sweep_.errors.size()); }
  void begin(SampleSink& sink) const override {
    static const ColumnInfo kQuantities[] = {{"dx0", "m"}, {"dy_dot0", "m/s"}, {"dtheta0", "deg"}};
    sink.on_abscissa(kQuantities[static_cast<int>(sweep_.quantity)]);
    sink.on_columns({{"t_star", "days"}, {"t_star_reached", "1"}});
  }
  UnitOutput run_unit(int unit, const std::function<bool()>&) const override {
    relative::TrialOffset offset;
    const double e = sweep_.errors[static_cast<std::size_t>(unit)];
    switch (sweep_.quantity) {
      case In::ErrorSweep::Quantity::kX0: offset.state[0] = e; break;
      case In::ErrorSweep::Quantity::kYDot0: offset.state[4] = e; break;
      case In::ErrorSweep::Quantity::kTheta0: offset.theta0_rad = e * kDegToRad; break;
    }
    const relative::TrialResult r = relative::run_trial(setup_.forces, setup_.target, setup_.start, offset, setup_.settings, cap_s_);
    UnitOutput out;
    out.rows.push_back({e, {r.t_star_s / kDay_s, r.reached ? 1.0 : 0.0}});
    return out;
  }
  RunOutcome merge(const std::vector<UnitOutput>&, SampleSink&) const override {
    RunOutcome out;
    add_initial_conditions(out.summary, setup_.theta0_deg, setup_.start, setup_.polar);
    return out;
  }

 private:
  In::ErrorSweep sweep_;
  double cap_s_;
  TrialSetup setup_;
};

}  // namespace

void validate_monte_carlo(const In& in, const JobTiming& timing, const JobLimits& limits, Errors& errors) {
  const auto finite = [](double v) { return std::isfinite(v); };
  const auto& mc = std::get<In::MonteCarlo>(in.mode);
  validate_capped_sweep(timing, limits, "the longest passive flight of a trial", "a Monte Carlo job samples its trials", errors);
  if (mc.cycles.empty()) errors.push_back({"inspection.monte_carlo.cycles", "a Monte Carlo needs at least one dispersion cycle"});
  if (mc.runs < 1 || mc.runs > 100000) errors.push_back({"inspection.monte_carlo.runs", "must be in [1, 100000]"});
  if (mc.first_run < 0 || mc.first_run > 100000000) errors.push_back({"inspection.monte_carlo.first_run", "must be in [0, 1e8]"});
  if (static_cast<double>(mc.runs) * static_cast<double>(mc.cycles.size()) > static_cast<double>(limits.max_samples)) {
    errors.push_back({"inspection.monte_carlo.runs", "runs x cycles exceeds the server's sample limit"});
  }
  for (std::size_t k = 0; k < mc.cycles.size(); ++k) {
    const In::MonteCarlo::Cycle& c = mc.cycles[k];
    const std::string path = "inspection.monte_carlo.cycles[" + std::to_string(k) + "]";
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
  validate_flight_steps(in, timing, limits, "a trial needs more integration steps than the server allows", errors);
}

std::unique_ptr<UnitPlan> plan_monte_carlo(const In& in, const JobTiming& timing) {
  return std::make_unique<MonteCarloPlan>(in, timing);
}

void validate_error_sweep(const In& in, const JobTiming& timing, const JobLimits& limits, Errors& errors) {
  const auto& sweep = std::get<In::ErrorSweep>(in.mode);
  validate_capped_sweep(timing, limits, "the longest passive flight of each error", "an error sweep samples its errors", errors);
  if (sweep.errors.empty() || sweep.errors.size() > 10000) {
    errors.push_back({"inspection.error_sweep.errors", "list 1 to 10000 error values"});
  }
  using Quantity = In::ErrorSweep::Quantity;
  const double bound = sweep.quantity == Quantity::kTheta0 ? 360 : sweep.quantity == Quantity::kYDot0 ? 100 : 1e5;
  for (double e : sweep.errors) {
    if (!std::isfinite(e) || std::abs(e) > bound) {
      errors.push_back({"inspection.error_sweep.errors", "values must be finite and within +-" + number(bound)});
      break;
    }
  }
  validate_flight_steps(in, timing, limits, "a flight needs more integration steps than the server allows", errors);
}

std::unique_ptr<UnitPlan> plan_error_sweep(const In& in, const JobTiming& timing) {
  return std::make_unique<ErrorSweepPlan>(in, timing);
}

}  // namespace orbitlab::scenario::inspection
