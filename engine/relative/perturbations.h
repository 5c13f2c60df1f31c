#pragma once
// S1 section 2.3.1 (figs 2.12, 2.13): the three disturbances of an inspection trajectory on a
// circular target orbit, taken one at a time — differential drag by (1.3), the J2 part of the
// Earth's field and the Moon by (1.2) — as the magnitude of the difference of the accelerations
// of inspector and target, and as the t* each gives alone.

#include <optional>

#include <Eigen/Core>

#include "engine/orbit/force_model.h"
#include "engine/relative/inspection.h"

namespace orbitlab::relative {

// (1.3), (4.1): P_y = rho_a V^2 Δσ along y, V = sqrt(mu/r) (the circular speed, as S1 uses),
// Δσ = σ_target - σ_inspector as S1 defines it ("of the target and the inspector"): positive when
// the target is braked harder and the inspector drifts ahead. The two-channel tables of chapter 4
// cannot tell the sign (the deviations just change sign); nadir-only control (Table 4.14) works
// only with this one.
double differential_drag_m_s2(double density_kg_m3, double ballistic_difference_m2_kg, double r_m, double mu);

struct MeanDifferentialAccelerations {
  double j2_m_s2 = 0;    // |a_J2(r_c) - a_J2(r_t)|, the J2 part of `j2_field` only
  double moon_m_s2 = 0;  // |a_M(r_c) - a_M(r_t)| of `moon_field`'s Moon
};
// Means over one target revolution along the nominal trajectory (1.1) from `relative` (S1
// averages ΔJ2 over a revolution because it depends on the argument of latitude).
// `j2_field`: J2 gravity; `moon_field`: point-mass gravity with the Moon.
MeanDifferentialAccelerations mean_differential_accelerations(const orbit::ForceModel& j2_field,
                                                              const orbit::ForceModel& moon_field,
                                                              const TargetOrbit& target, const RelativeState& relative,
                                                              double step_s);

// Passive flight by (1.3) under a constant differential drag (circular target of radius r_m) with
// the centre-drift deformation of passive_flight.h and its t* located between steps.
struct PlanarDragFlightResult {
  std::optional<double> t_star_s;  // nullopt: (1.5) held for the whole duration
  double rho_max_m = 0;            // of the nominal trajectory (no drag)
  double max_deformation = 0;
  double duration_s = 0;
};
PlanarDragFlightResult run_planar_drag_flight(double r_m, double mu, const Eigen::Vector4d& start, double drag_m_s2,
                                              double threshold, double step_s, double duration_s);

}  // namespace orbitlab::relative
