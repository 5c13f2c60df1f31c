#pragma once
// The `orbit` job kind: one spacecraft propagated from osculating Keplerian elements with a
// point-mass or J2 Earth and fixed-step RK4, in the Earth-centred inertial frame of the mean
// equator and equinox of date. Inputs are in the API's edge units (km, deg) and named so;
// everything past validation is SI.

#include <optional>
#include <string>
#include <vector>

#include "engine/environment/atmosphere.h"
#include "engine/environment/gravity.h"
#include "engine/orbit/force_model.h"
#include "engine/core/kepler.h"
#include "engine/scenario/run.h"

namespace orbitlab::scenario {

// The force model's own choice of field (the proto's `gravity` maps to it once, in the server).
using OrbitGravity = orbit::ForceModelSettings::Gravity;

struct DragInput {
  environment::AtmosphereKind atmosphere = environment::AtmosphereKind::kGost2004;
  double cd_area_over_mass_m2_kg = 0;
  double f10_7_sfu = 150;
  double f81_sfu = 150;
  double ap = 12;
  std::vector<double> ap_history;  // NRLMSISE-00 only: empty, or the model's 7-element 3-hour history
};

struct OrbitScenarioInput {
  // Size: both apsis altitudes (above the WGS-84 equatorial radius), or a and e.
  std::optional<double> perigee_altitude_km;
  std::optional<double> apogee_altitude_km;
  std::optional<double> semi_major_axis_km;
  std::optional<double> eccentricity;
  double inclination_deg = 0;
  double raan_deg = 0;
  double arg_perigee_deg = 0;
  double initial_arg_latitude_deg = 0;
  OrbitGravity gravity = OrbitGravity::kJ2;
  std::optional<int> gravity_degree;  // spherical harmonics only; default kDefaultGravityDegree
  std::optional<int> gravity_order;   // default = degree
  std::optional<double> step_s;
  std::string epoch_utc;              // ISO 8601 UTC; empty = J2000.0
  std::optional<DragInput> drag;
  bool sun_gravity = false;
  bool moon_gravity = false;
  bool moon_two_body_s1 = false;  // S1's two-body Moon instead of the analytic series
  orbit::Formulation formulation = orbit::Formulation::kInertial;
  bool adaptive = false;                 // RKF7(8) instead of fixed-step RK4
  std::optional<double> rel_tolerance;   // RKF78 only; default kDefaultRelTolerance
};

inline constexpr double kDefaultRelTolerance = 1e-12;

inline constexpr double kDefaultOrbitStep_s = 10.0;
inline constexpr int kDefaultGravityDegree = 16;
inline constexpr const char* kDefaultEpochUtc = "2000-01-01T12:00:00Z";

// Errors use paths under "orbit." (the JSON field names). Empty means valid.
std::vector<FieldError> validate_orbit_scenario(const OrbitScenarioInput& input,
                                                const JobTiming& timing,
                                                const JobLimits& limits);

// Conserved energy integral of the chosen field: the specific energy v^2/2 - U for the point-mass
// and J2 fields (static and axially symmetric in the inertial frame) and the Jacobi integral
// v^2/2 - U - w_E . (r x v) for the Earth-fixed harmonic field (uniformly rotating). The sampled
// `energy_drift` is its relative change: a measure of integration error for gravity alone, the
// physical energy change when drag or third bodies act.

// Initial osculating elements in SI; input must be valid.
kepler::Elements initial_elements(const OrbitScenarioInput& input);

// The force model an orbit input describes (input must be valid).
orbit::ForceModelSettings force_model_settings(const OrbitScenarioInput& input);

// The columns of every sample, in order.
std::vector<ColumnInfo> orbit_columns();

// Runs a validated scenario. Throws std::invalid_argument on invalid input and
// std::runtime_error when the state stops being physical (non-finite, below the surface).
RunOutcome run_orbit_scenario(const OrbitScenarioInput& input, const JobTiming& timing,
                              SampleSink& sink, RunControl& control);

}  // namespace orbitlab::scenario
