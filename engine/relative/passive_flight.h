#pragma once
// S1 sections 1.2 and 2.3: passive flight of the inspector about the target under J2 (and the
// Moon on high orbits) by the two-spacecraft methodology (1.2) — both propagated in ECI by RK4,
// differenced, rotated into OSK — with the admissible-deformation test (1.5), the technical
// stability time t* and the allowed region (1.6).
//
// S1 leaves the deformation Δ of (1.5) undefined operationally; orbitlab defines it as:
//  - centre drift (circular and low-e targets): the centre of the osculating relative ellipse,
//    c = (4x + 2y'/n, y - 2x'/n) with n the target's instantaneous orbital rate (the HCW
//    ellipse through the current state), and Δ(t) = |c(t) - c(0)|, Δ̄ = Δ / ρ*max;
//  - revolution size (high-eccentricity targets): for each target revolution k the largest
//    distance ρmax,k, and Δ̄ = |ρmax,k - ρ*max| / ρ*max, known at the end of each revolution.
// ρ*max, ρ*min are the extreme distances of the nominal trajectory over one revolution by (1.1).
// t* is the first time Δ̄ exceeds the threshold (0.05), located between steps by linear
// interpolation for the centre drift and to the end of the revolution for the size criterion.

#include <functional>
#include <optional>

#include "engine/orbit/force_model.h"
#include "engine/relative/inspection.h"

namespace orbitlab::relative {

struct NominalSizes {
  double rho_max_m = 0;
  double rho_min_m = 0;
  double closure_m = 0;  // distance from the start after the period (about 0 when closed)
};
// Extreme distances over one target period of the trajectory from `relative` by (1.1).
NominalSizes nominal_sizes(const TargetPolar& target, const RelativeState& relative, double mu,
                           double period_s, double step_s);

// The centre of the HCW ellipse through the in-plane relative state, n the target's orbital rate:
// what the centre-drift deformation measure follows.
Eigen::Vector2d ellipse_centre(const RelativeState& relative, double n_rad_s);

enum class DeformationMeasure { kAuto, kCentreDrift, kRevolutionSize };

struct PassiveFlightSettings {
  double step_s = 10;
  double threshold = 0.05;  // (1.5)
  DeformationMeasure measure = DeformationMeasure::kAuto;  // auto: centre drift for e < 0.1
  // Allowed region (1.6) as factors of the nominal sizes: ρmin·min_factor < ρ < ρmax·max_factor.
  double region_min_factor = 0.8;
  double region_max_factor = 1.2;
};

struct PassiveSample {
  double t_s = 0;
  RelativeState relative;
  double distance_m = 0;
  double deformation = 0;  // Δ̄ (the size criterion: of the last completed revolution)
};

struct PassiveFlightResult {
  std::optional<double> t_star_s;       // (1.5) broken; nullopt: held for the whole run
  std::optional<double> region_exit_s;  // (1.6) left
  NominalSizes nominal;
  DeformationMeasure measure = DeformationMeasure::kCentreDrift;
  double max_deformation = 0;
  double duration_s = 0;  // simulated
  bool stopped = false;   // the callback asked to stop
};

// Propagates from `relative` (in OSK at t = 0) for up to `duration_s`, calling `on_sample` at
// t = 0, sample_interval_s, 2 sample_interval_s, ... and at the end; it returns false to stop.
// stop_at_t_star ends the run when (1.5) first breaks (the scans need nothing after it).
PassiveFlightResult run_passive_flight(const orbit::ForceModel& forces, const TargetOrbit& target,
                                       const RelativeState& relative, const PassiveFlightSettings& settings,
                                       double duration_s, double sample_interval_s, bool stop_at_t_star,
                                       const std::function<bool(const PassiveSample&)>& on_sample);

}  // namespace orbitlab::relative
