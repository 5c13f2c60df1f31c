#pragma once
// The checks validation is written with: each names the field's path and states its rule in one
// wording, so a range is written once (here, or beside the settings it guards) and never
// retyped. Used by every scenario's validate function.

#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

#include "engine/scenario/run.h"

namespace orbitlab::scenario {

struct Interval {
  double lo, hi;
  bool lo_open = false, hi_open = false;
  bool contains(double v) const {  // false for NaN
    return (lo_open ? v > lo : v >= lo) && (hi_open ? v < hi : v <= hi);
  }
  std::string text() const {  // "[0, 0.95)"
    char buffer[64];
    std::snprintf(buffer, sizeof buffer, "%c%g, %g%c", lo_open ? '(' : '[', lo, hi, hi_open ? ')' : ']');
    return buffer;
  }
};

// Ranges that more than one field shares.
namespace ranges {
inline constexpr Interval kEccentricity{0, 0.95, false, true};  // bound orbits the models handle
inline constexpr Interval kPerigeeAltitude_km{100, 100000};
inline constexpr Interval kInclination_deg{0, 180};
}  // namespace ranges

// "must be in [lo, hi] unit" unless value lies in range.
inline void require_in(std::vector<FieldError>& errors, const std::string& path, double value, const Interval& range,
                       const std::string& unit = "") {
  if (!range.contains(value)) errors.push_back({path, "must be in " + range.text() + (unit.empty() ? "" : " " + unit)});
}

// "values must be in [lo, hi] unit" once, if any value lies outside.
inline void require_each_in(std::vector<FieldError>& errors, const std::string& path, const std::vector<double>& values,
                            const Interval& range, const std::string& unit = "") {
  for (double v : values) {
    if (!range.contains(v)) {
      errors.push_back({path, "values must be in " + range.text() + (unit.empty() ? "" : " " + unit)});
      return;
    }
  }
}

// `message` unless ok.
inline void require(std::vector<FieldError>& errors, const std::string& path, bool ok, const std::string& message) {
  if (!ok) errors.push_back({path, message});
}

}  // namespace orbitlab::scenario
