#pragma once
// What the inspection modes share: the target and the designed start from the input, the force
// model, passive-flight settings, column helpers, and the validation helpers of every mode.
// Each mode lives in its own file beside this one (modes.h lists them).

#include <initializer_list>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "engine/orbit/force_model.h"
#include "engine/relative/inspection.h"
#include "engine/relative/monte_carlo.h"
#include "engine/relative/passive_flight.h"
#include "engine/scenario/inspection_scenario.h"
#include "engine/scenario/units.h"
#include "engine/scenario/validation.h"

namespace orbitlab::scenario::inspection {

using In = InspectionScenarioInput;
inline constexpr double kDay_s = 86400;
// Circular targets of the drag studies (1.3): where the exponential atmosphere is meant.
inline constexpr Interval kCircularTargetAltitude_km{150, 3000};

// "%g": the short numbers in column and metric names.
std::string number(double v);
bool finite3(const std::vector<double>& v);

relative::TargetOrbit target_of(const In& in, double arg_latitude_deg);
// theta_0: the given argument of latitude, or theta_0*_k of (2.12) for critical_argument = k.
double initial_arg_latitude_deg(const In& in);
Eigen::Vector3d initial_position(const In& in);  // default (5 km, 0, 0)
relative::RelativeState initial_state(const In& in, const relative::TargetPolar& p, double mu);
orbit::ForceModel forces_of(const In& in, bool moon);
relative::PassiveFlightSettings flight_settings(const In& in);
// The flight's step: step_s, else the integrator's default (RK4 10 s, Adams 40 s, RKF78's first 10 s).
double flight_step_s(const In& in);
// The step a flight's cost is bounded with (RKF78 as if it took RK4's default).
double flight_cost_step_s(const In& in);

extern const std::vector<ColumnInfo> kRelativeColumns;  // x, y, z, x', y', z', distance
std::vector<double> relative_row(const relative::RelativeState& rel);
void add_initial_conditions(std::vector<SummaryMetric>& m, double theta0_deg, const relative::RelativeState& rel,
                            const relative::TargetPolar& p);
// The empirical distribution of `days` at each of `at_days`: a series `stem` placed by Metric.at,
// each element named stem + "_" + d + "d" + suffix (F(t*) of figs 2.24-2.27, F(Σt*) of fig 3.19).
void add_distribution_points(std::vector<SummaryMetric>& m, const std::vector<double>& days,
                             std::initializer_list<double> at_days, const std::string& stem, const std::string& suffix);

// The starts of a family or size scan: positions_m as triples, or the start's one position.
std::vector<Eigen::Vector3d> starts_of(const In& in, const std::vector<double>& positions_m);
// "_x5km", "_y2km", "_x1km_y4km": the non-zero coordinates of a start.
std::string start_label(const Eigen::Vector3d& rho);

// What every trial of a Monte Carlo or an error sweep shares: the force model, the nominal
// target and the designed start.
struct TrialSetup {
  explicit TrialSetup(const In& in);
  orbit::ForceModel forces;
  double theta0_deg;
  relative::TargetOrbit target;
  relative::TargetPolar polar;
  relative::RelativeState start;
  relative::PassiveFlightSettings settings;
};

// The units of a case campaign (continuous control, impulse maintenance): units 0 .. cases - 1
// are the cases' own flights; after them, for each case in turn, batches of its error runs.
class CaseUnits {
 public:
  struct Batch {
    std::size_t case_index;
    int first, size;  // the case's runs first .. first + size - 1
  };
  CaseUnits(const std::vector<int>& runs_per_case, int runs_per_unit);
  // `runs_of(case)`: how many error runs the case asks for.
  template <class Case, class RunsOf>
  CaseUnits(const std::vector<Case>& cases, RunsOf runs_of, int runs_per_unit)
      : CaseUnits(runs_per_case(cases, runs_of), runs_per_unit) {}
  int count() const { return static_cast<int>(cases_ + batches_.size()); }
  bool is_case(int unit) const { return unit < static_cast<int>(cases_); }
  const Batch& batch(int unit) const { return batches_[static_cast<std::size_t>(unit) - cases_]; }
  // A case's flight weighs 1, a batch its number of runs (they dominate when there are any).
  double weight(int unit) const { return is_case(unit) ? 1.0 : batch(unit).size; }
  // The units holding case k's batches, in run order.
  std::vector<std::size_t> batches_of(std::size_t k) const;

 private:
  template <class Case, class RunsOf>
  static std::vector<int> runs_per_case(const std::vector<Case>& cases, RunsOf runs_of) {
    std::vector<int> runs;
    for (const Case& c : cases) runs.push_back(runs_of(c));
    return runs;
  }
  std::size_t cases_;
  std::vector<Batch> batches_;
};

// Row j of a table whose columns are the cases' blocks side by side: the case flights' outputs
// hold their block (rows x per_case) as series[0].
void case_table_row(const std::vector<UnitOutput>& outputs, std::size_t cases, std::size_t per_case, std::size_t j,
                    std::vector<double>& row);

// A theta_0 scan (`path`: its message): start <= end, a positive step, at most 3600 points.
bool validate_scan_range(const In::ScanRange& scan, const std::string& path, std::vector<FieldError>& errors);

// The modes whose samples are not indexed by time: duration_s caps each flight (`cap` says
// which), sample_interval_s must stay unset (`samples` says what they sample instead).
void validate_capped_sweep(const JobTiming& timing, const JobLimits& limits, const std::string& cap, const std::string& samples,
                           std::vector<FieldError>& errors);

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

}  // namespace orbitlab::scenario::inspection
