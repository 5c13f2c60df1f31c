#pragma once
// The checks validation is written with: each names the field's path and states its rule in one
// wording, so a range is written once (here, or beside the settings it guards) and never
// retyped. Used by every scenario's validate function.

#include <cmath>
#include <cstdio>
#include <optional>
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
inline constexpr Interval kOrbitRate_rad_s{0, 0.01, true, true};  // omega_0 of a satellite orbit
}  // namespace ranges

// "must be in [lo, hi] unit" unless value lies in range.
inline void require_in(std::vector<FieldError>& errors, const std::string& path, double value, const Interval& range,
                       const std::string& unit = "") {
  if (!range.contains(value)) errors.push_back({path, "must be in " + range.text() + (unit.empty() ? "" : " " + unit)});
}

// The same for a setting that may be left unset (its default is valid).
inline void require_in(std::vector<FieldError>& errors, const std::string& path, const std::optional<double>& value,
                       const Interval& range, const std::string& unit = "") {
  if (value) require_in(errors, path, *value, range, unit);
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

// A finite angle in degrees (within +-bound_deg when given).
inline void require_angle(std::vector<FieldError>& errors, const std::string& path, double value_deg,
                          double bound_deg = INFINITY) {
  if (!std::isfinite(value_deg) || std::abs(value_deg) > bound_deg) {
    char bound[32];
    std::snprintf(bound, sizeof bound, "%g", bound_deg);
    errors.push_back({path, std::isfinite(bound_deg) ? "must be a finite angle within +-" + std::string(bound) + " deg"
                                                     : "must be a finite angle in degrees"});
  }
}

// A 3-vector setting: unset (empty) or 3 finite values.
inline void require_vector3(std::vector<FieldError>& errors, const std::string& path, const std::vector<double>& v) {
  if (!v.empty() && (v.size() != 3 || !std::isfinite(v[0]) || !std::isfinite(v[1]) || !std::isfinite(v[2]))) {
    errors.push_back({path, "must list 3 finite values (axes 1, 2, 3)"});
  }
}

// Principal moments of inertia (given as 3 finite values) of a rigid body: positive, and each
// at most the sum of the other two. Returns whether they are.
inline bool require_rigid_body_inertia(std::vector<FieldError>& errors, const std::string& path, const std::vector<double>& i) {
  const bool ok = i[0] > 0 && i[1] > 0 && i[2] > 0 && i[0] + i[1] >= i[2] && i[1] + i[2] >= i[0] && i[0] + i[2] >= i[1];
  if (!ok) errors.push_back({path, "must be positive and satisfy the triangle inequalities of a rigid body"});
  return ok;
}

// An ISO 8601 UTC epoch (empty: the scenario's default) between 1972, where the leap-second
// table starts, and 2199.
void require_epoch_utc(std::vector<FieldError>& errors, const std::string& path, const std::string& epoch_utc);

}  // namespace orbitlab::scenario
