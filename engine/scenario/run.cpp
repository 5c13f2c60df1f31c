#include "engine/scenario/run.h"

#include <cmath>
#include <sstream>

namespace orbitlab::scenario {

namespace {
// Tolerance for "the duration is on the sample grid", relative to the interval.
constexpr double kGridTolerance = 1e-9;

std::string format_number(double value) {
  std::ostringstream out;
  out << value;
  return out.str();
}
}  // namespace

std::size_t sample_count(const JobTiming& timing) {
  const double ratio = timing.duration_s / timing.sample_interval_s;
  const double whole = std::floor(ratio + kGridTolerance);
  const bool off_grid = ratio - whole > kGridTolerance;
  return static_cast<std::size_t>(whole) + 1 + (off_grid ? 1 : 0);
}

std::vector<double> sample_times(const JobTiming& timing) {
  const std::size_t n = sample_count(timing);
  std::vector<double> times;
  times.reserve(n);
  for (std::size_t k = 0; k + 1 < n; ++k) times.push_back(k * timing.sample_interval_s);
  times.push_back(timing.duration_s);
  return times;
}

void validate_timing(const JobTiming& timing, const JobLimits& limits,
                     std::vector<FieldError>& errors) {
  bool usable = true;
  if (!std::isfinite(timing.duration_s) || timing.duration_s <= 0) {
    errors.push_back({"duration_s", "must be a positive number of seconds"});
    usable = false;
  } else if (timing.duration_s > limits.max_duration_s) {
    errors.push_back({"duration_s", "exceeds the server limit of " +
                                        format_number(limits.max_duration_s) + " s"});
    usable = false;
  }
  if (!std::isfinite(timing.sample_interval_s) || timing.sample_interval_s <= 0) {
    errors.push_back({"sample_interval_s", "must be a positive number of seconds"});
    usable = false;
  }
  if (!usable) return;
  const double samples = timing.duration_s / timing.sample_interval_s + 2;
  if (samples > static_cast<double>(limits.max_samples)) {
    errors.push_back({"sample_interval_s",
                      "gives about " + format_number(std::floor(samples)) +
                          " samples, more than the server limit of " +
                          std::to_string(limits.max_samples) + "; use a larger interval"});
  }
}

}  // namespace orbitlab::scenario
