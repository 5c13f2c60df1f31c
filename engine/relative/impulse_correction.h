#pragma once
// S1 section 3.1: keeping the inspection going past t* with single impulses onto the osculating
// relative trajectory — the energy-matched (2.8) trajectory through the current position, as if
// the field were central from now on (S1's "osculating trajectory of relative motion").
//
// Algorithm (S1 3.1, with the choices S1 leaves open stated):
//  1. passive flight by (1.2) until (1.5) breaks, Δ measured against the current reference
//     trajectory (the nominal, then each new osculating one), as in passive_flight.h;
//  2. on the next target revolution, at the four arguments of latitude θ0*1..4 of (2.12), the
//     osculating trajectory through the inspector's position; its sizes ρ*max, ρ*min over one
//     revolution of (1.1);
//  3. the candidate whose sizes are closest to the original nominal's (sum of the two absolute
//     differences), or a fixed one of the four;
//  4. ΔV = ρ̃' − ρ'_B (the new velocity minus the current one: S1's (3.1) prints the difference
//     the other way round), applied there; the osculating trajectory becomes the reference.
// Spacecraft constraints: a fixed impulse magnitude along the local vertical (SamSat-M: zenith
// only; the candidate is then the one whose post-impulse sizes are closest), a ΔV budget, a
// keep-out sphere, at most one impulse per revolution (the algorithm never fires twice in one).

#include <functional>
#include <optional>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "engine/orbit/force_model.h"
#include "engine/relative/passive_flight.h"

namespace orbitlab::relative {

// Where a correction may happen on the next revolution (S1 3.1.1, fig 3.5):
//  - the four θ0* of (2.12) (point k = 1..4);
//  - A, B: where the flight crosses the original nominal trajectory (taken as its HCW ellipse,
//    centre and semi-axes ρ*min, ρ*max): A entering it (point 1), B leaving it (point 2);
//  - C, D: where it crosses the local vertical (y = 0): C on the zenith side (1), D on the nadir
//    side (2). (Fig 3.5 is not legible; these are orbitlab's labels.)
// In every case the inspector is put on the osculating trajectory there.
enum class CorrectionPoints { kCriticalArguments, kNominalCrossings, kLocalVertical };

struct CorrectionSettings {
  PassiveFlightSettings flight;     // step, threshold (1.5), deformation measure
  CorrectionPoints points = CorrectionPoints::kCriticalArguments;
  std::optional<int> fixed_point;   // always this one of them (1..4 or 1..2); unset: the closest
  int max_impulses = 10;
  double budget_m_s = 1e9;          // total ΔV allowed
  std::optional<double> fixed_magnitude_m_s;  // every impulse this size, to zenith (+x)
  double keep_out_m = 0;            // the mission ends inside this distance
  double duration_s = 70 * 86400.0; // mission time
  // A passive stretch this long ends in a correction as if (1.5) had broken (S1's Table 3.3 caps
  // each at 70 days); unset: only (1.5) ends it.
  std::optional<double> max_passive_s;
  // Section 3.2's methodology: leaving the allowed region (1.6) of the original nominal
  // (flight.region_*_factor of its ρ*min, ρ*max) also calls for a correction.
  bool region_trigger = false;
  // The osculating trajectory matches the energies in the whole gravity field (J2 included), not
  // only in S1's central field (2.8): a correction off the x axis then leaves no J2 energy
  // mismatch to drift on.
  bool match_field_energy = false;
  // Other readings of (3.1)'s osculating trajectory (Table 3.1 does not print its own): HCW's
  // drift-free condition (x' = θ' y / 2, y' = -2 θ' x) instead of equal energies, or (2.8) with
  // the target's nominal circular state (this radius, r' = 0, θ' = sqrt(mu / r^3)) instead of
  // its osculating one.
  bool hill_drift_free = false;
  std::optional<double> nominal_target_radius_m;
  // Added to every impulse as flown (execution errors, Table 3.5); unset: none.
  std::function<Eigen::Vector3d()> execution_error;
};

struct Correction {
  double t_s = 0;             // when applied
  double t_star_s = 0;        // passive time after it until (1.5) breaks (or the mission or stretch ends)
  int point = 0;              // k of θ0*_k
  double theta_rad = 0;       // the target's argument of latitude there
  Eigen::Vector3d position_m = Eigen::Vector3d::Zero();   // the inspector's, in OSK
  Eigen::Vector3d delta_v_m_s = Eigen::Vector3d::Zero();  // in OSK
  double alpha_rad = 0;       // angle between ΔV and the local vertical (the x axis), 0..π/2
  NominalSizes sizes_after;   // of the trajectory the inspector is put on
};

enum class MaintenanceEnd { kDuration, kImpulses, kBudget, kKeepOut, kNoCandidate };
std::string to_string(MaintenanceEnd end);

struct MaintenanceResult {
  std::vector<Correction> corrections;
  NominalSizes nominal;          // the original nominal's sizes
  double total_delta_v_m_s = 0;
  double initial_t_star_s = 0;   // the first passive stretch, before any correction
  double total_t_star_s = 0;     // sum of the corrections' t* (S1's Σt*)
  double duration_s = 0;         // simulated
  MaintenanceEnd end = MaintenanceEnd::kDuration;
  bool stopped = false;          // the callback asked to stop
};

// `on_sample` (optional) sees the flight every `sample_interval_s` and returns false to stop.
MaintenanceResult run_impulse_maintenance(const orbit::ForceModel& forces, const TargetOrbit& target,
                                          const RelativeState& relative, const CorrectionSettings& settings,
                                          double sample_interval_s = 0,
                                          const std::function<bool(const PassiveSample&)>& on_sample = {});

}  // namespace orbitlab::relative
