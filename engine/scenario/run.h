#pragma once
// What every scenario run shares: validation errors with field paths, the sample sink a run
// feeds, and the control through which its caller observes progress and asks it to stop.
// The engine calls these synchronously from the caller's thread; it owns no threads or I/O.

#include <cstddef>
#include <limits>
#include <functional>
#include <span>
#include <optional>
#include <string>
#include <vector>

namespace orbitlab::scenario {

// A rejected input field. `path` uses the API's JSON field names, e.g. "orbit.eccentricity".
struct FieldError {
  std::string path;
  std::string message;
};

// Limits the caller (the server) imposes on a job; checked by validation.
struct JobLimits {
  double max_duration_s = 400.0 * 86400.0;
  std::size_t max_samples = 200000;
  double max_integration_steps = 5e8;
  // No limits: what a run checks its input against (the server's limits are the caller's
  // policy, checked at submission, and may be raised by its configuration).
  static JobLimits unbounded() {
    return {std::numeric_limits<double>::infinity(), std::numeric_limits<std::size_t>::max(),
            std::numeric_limits<double>::infinity()};
  }
};

// Timing fields shared by every job kind.
struct JobTiming {
  double duration_s = 0;
  double sample_interval_s = 0;
};

// A result says its structure (the dashboard never decodes names): a column or metric that
// belongs to one case or cycle of a job names it in `group` and its quantity without the
// group's suffix in `quantity` (name = quantity + "_" + group).
struct ColumnInfo {
  std::string name;
  std::string unit;
  std::string group = {};
  std::string quantity = {};
};

struct SummaryMetric {
  std::string name;
  double value;
  std::string unit;
  std::string group = {};
  std::string quantity = {};
  std::string value_name = {};  // an enumeration's value by name (e.g. how a mission ended)
  // An element of a list of like metrics: the list's name and the element's position.
  std::string series = {};
  std::optional<int> index = {};
  enum class Kind { kNumber, kFlag, kLowerBound };
  // A flag is 1 = yes, 0 = no; a lower bound is a quantity the run's cap cut short (t* > value).
  Kind kind = Kind::kNumber;
  // An element of a series that samples a function (F(t*) at 0.25 days): where, in at_unit.
  std::optional<double> at = {};
  std::string at_unit = {};
};

inline SummaryMetric flag_metric(std::string name, bool yes) {
  SummaryMetric m{std::move(name), yes ? 1.0 : 0.0, ""};
  m.kind = SummaryMetric::Kind::kFlag;
  return m;
}

// `value` of a quantity that was not reached before the run's cap: a lower bound when capped.
inline SummaryMetric capped_metric(std::string name, double value, std::string unit, bool capped) {
  SummaryMetric m{std::move(name), value, std::move(unit)};
  if (capped) m.kind = SummaryMetric::Kind::kLowerBound;
  return m;
}

// Element `index` of the series `series` (its name stays `name`, as results always had it).
inline SummaryMetric series_element(std::string name, double value, std::string unit, std::string series, int index) {
  SummaryMetric m{std::move(name), value, std::move(unit)};
  m.series = std::move(series);
  m.index = index;
  return m;
}

// Marks columns or metrics [first, end) as the group's: name = quantity + "_" + group.
template <class Item>
void assign_group(std::vector<Item>& items, std::size_t first, const std::string& group) {
  if (group.empty()) return;
  const std::string suffix = "_" + group;
  for (std::size_t k = first; k < items.size(); ++k) {
    Item& item = items[k];
    item.group = group;
    const bool suffixed = item.name.size() > suffix.size() && item.name.compare(item.name.size() - suffix.size(), suffix.size(), suffix) == 0;
    item.quantity = suffixed ? item.name.substr(0, item.name.size() - suffix.size()) : item.name;
  }
}

class SampleSink {
 public:
  virtual ~SampleSink() = default;
  // Called before on_columns when the samples' abscissa is not time: t_s then holds this
  // quantity (e.g. theta0 in deg for a scan). Time jobs never call it.
  virtual void on_abscissa(const ColumnInfo& abscissa) { (void)abscissa; }
  // Called once, before the first sample.
  virtual void on_columns(const std::vector<ColumnInfo>& columns) = 0;
  virtual void on_sample(double t_s, std::span<const double> values) = 0;
};

class RunControl {
 public:
  virtual ~RunControl() = default;
  // Polled at least once per integration step; true makes the run return kCancelled.
  virtual bool stop_requested() const = 0;
  // Fraction of simulated time done, 0..1, reported after every sample.
  virtual void on_progress(double fraction) = 0;
  // Calls task(0), ..., task(count - 1), in any order and possibly at once on the caller's
  // threads (the engine has none): independent work such as Monte Carlo trials. Each task
  // must touch only its own outputs. Default: one after another on the calling thread.
  virtual void parallel_for(int count, const std::function<void(int)>& task) {
    for (int k = 0; k < count; ++k) task(k);
  }
};

enum class RunStatus { kCompleted, kCancelled };

struct RunOutcome {
  RunStatus status = RunStatus::kCompleted;
  std::vector<SummaryMetric> summary;
};

// Number of samples a run with this timing produces: t = 0, dt, 2 dt, ..., and a final one at
// the duration when it is not on the grid.
std::size_t sample_count(const JobTiming& timing);

// Appends the errors of the shared timing fields (duration, interval, sample count).
void validate_timing(const JobTiming& timing, const JobLimits& limits,
                     std::vector<FieldError>& errors);

// Sample times in order; the same rule as sample_count.
std::vector<double> sample_times(const JobTiming& timing);

}  // namespace orbitlab::scenario
