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
//
// Three integrators: the seeds' RK4 at a fixed step (10 s); RKF7(8) on steps of its own choosing
// and Adams-Bashforth-Moulton 8 at a fixed step (40 s: three derivatives a minute against RK4's
// 24, and more accurate), both with quintic Hermite dense output between steps; with these
// (1.5) and (1.6) are checked at every step's end and at least every monitor_interval_s, and t*
// is found by bisection on the interpolant.

#include <functional>
#include <optional>

#include "engine/integrate/adams.h"
#include "engine/integrate/embedded_rk78.h"
#include "engine/orbit/force_model.h"
#include "engine/relative/inspection.h"

namespace orbitlab::relative {

struct NominalSizes {
  double rho_max_m = 0;
  double rho_min_m = 0;
  double closure_m = 0;  // distance from the start after the period (about 0 when closed)
};
// The target's Keplerian period from its perigee altitude and eccentricity.
double target_period_s(const TargetOrbit& target, double mu);
// The target's r, r', argument of latitude in [0, 2 pi) and its rate, from its ECI state.
TargetPolar target_polar_of(const frames::State& target, double mu);

// Extreme distances over one target period of the trajectory from `relative` by (1.1).
NominalSizes nominal_sizes(const TargetPolar& target, const RelativeState& relative, double mu,
                           double period_s, double step_s);

// The centre of the HCW ellipse through the in-plane relative state, n the target's orbital rate:
// what the centre-drift deformation measure follows.
Eigen::Vector2d ellipse_centre(const RelativeState& relative, double n_rad_s);

// (1.2)'s state: target r, v; inspector r, v; and, when the force model uses S1's two-body Moon,
// the Moon's r, v (N = 18). Without the Moon the dense integrators carry the 12 spacecraft
// coordinates alone: a third less vector work per step and the same numbers (the Moon's six
// are zeros that enter nothing). FlightState is the whole state, zeros where no Moon is flown.
template <int N>
using FlightStateOf = Eigen::Matrix<double, N, 1>;
using FlightState = FlightStateOf<18>;

// (1.2)'s right-hand side: both spacecraft feel the same third bodies, computed once.
template <int N = 18>
struct FlightDerivative {
  const orbit::ForceModel* forces;
  FlightStateOf<N> operator()(double t, const FlightStateOf<N>& x) const;
};
FlightState flight_start(const orbit::ForceModel& forces, const TargetOrbit& target, const RelativeState& relative);

// The two spacecraft of (1.2) in ECI — target, inspector and, when the force model uses S1's
// two-body Moon, the Moon integrated along (it then costs no Kepler solve per evaluation) —
// stepped by RK4. A value type: a copy is a snapshot to return to.
class TwoSpacecraftFlight {
 public:
  TwoSpacecraftFlight(const orbit::ForceModel& forces, const TargetOrbit& target, const RelativeState& relative);
  void step(double h_s);
  double time() const { return t_; }
  frames::State target() const;
  frames::State inspector() const;
  RelativeState relative() const;  // in the target's OSK now
  // An impulse: adds Δρ' (as seen in OSK) to the inspector's velocity.
  void apply_impulse(const Eigen::Vector3d& delta_rho_dot_m_s);
  TargetPolar target_polar() const { return target_polar_of(target(), forces_->mu()); }

 private:
  const orbit::ForceModel* forces_;
  FlightState y_ = FlightState::Zero();
  double t_ = 0;
};

// The target and the inspector at one instant.
struct FlightInstant {
  double t_s = 0;
  frames::State target;
  RelativeState relative;  // in the target's OSK
  double rate_rad_s = 0;   // the target's orbital rate |r x v| / r^2 (the OSK's)
};

FlightInstant flight_instant(double t_s, const frames::State& target, const frames::State& inspector);
// The instant t of a step from (t0, y0, y0') to (t1, y1, y1') by quintic Hermite interpolation.
// The inspector is interpolated relative to the target (Hermite is linear in its data, so this
// is the difference of the two interpolants without the cancellation of two 7000 km vectors).
template <int N>
FlightInstant interpolate_flight(double t_s, double t0_s, const FlightStateOf<N>& y0, const FlightStateOf<N>& dy0,
                                 double t1_s, const FlightStateOf<N>& y1, const FlightStateOf<N>& dy1);
// The whole state at t the same way (the inspector as the target plus the interpolated offset):
// what a flight restarts from after an impulse at an instant inside a step.
template <int N>
FlightState interpolate_state(double t_s, double t0_s, const FlightStateOf<N>& y0, const FlightStateOf<N>& dy0,
                              double t1_s, const FlightStateOf<N>& y1, const FlightStateOf<N>& dy1);
// Adds Δρ' (as seen in the target's OSK) to the inspector's inertial velocity in `state`.
void apply_impulse(FlightState& state, const Eigen::Vector3d& delta_rho_dot_m_s);

// RKF7(8)'s steps per target revolution at most: keeps the Hermite interpolant's error in the
// relative state ~1e-4 m on LEO (rho (n h)^6 / 46080 with n h = 2 pi / 24), far below any
// deformation threshold, whatever step the tolerance would allow.
constexpr double kMaxFlightStepsPerRevolution = 24;

// The same flight on RKF7(8): advance() takes one step of the integrator's choice (at most
// max_step_s) not beyond t_limit_s; at() reads any instant of the last step. N = 12 refuses a
// force model with the two-body Moon.
template <int N = 18>
class AdaptiveTwoSpacecraftFlight {
 public:
  AdaptiveTwoSpacecraftFlight(const orbit::ForceModel& forces, const TargetOrbit& target, const RelativeState& relative,
                              double rel_tolerance, double first_step_s, double max_step_s);
  void advance(double t_limit_s) { integrator_.step(t_limit_s); }
  double time() const { return integrator_.time(); }
  double step_start() const { return integrator_.previous_time(); }
  FlightInstant at(double t_s) const;  // t in [step_start(), time()]
  FlightInstant now() const;
  FlightState state_at(double t_s) const;  // by a step from the last step's start to t
  // Goes on from `state` at t (an impulse's instant): the steps before are forgotten.
  void restart(double t_s, const FlightState& state);
  std::size_t steps() const { return steps_before_ + integrator_.accepted_steps(); }

 private:
  const orbit::ForceModel* forces_;
  integrate::EmbeddedRk78<N, FlightDerivative<N>> integrator_;
  integrate::EmbeddedRk78Settings settings_;
  std::size_t steps_before_ = 0;  // before the last restart
};

// The same flight by Adams-Bashforth-Moulton 8 (PECE) at a fixed step: two derivatives a step.
// advance() takes the next step whatever the limit (a run reads its last instants from it).
template <int N = 18>
class MultistepTwoSpacecraftFlight {
 public:
  MultistepTwoSpacecraftFlight(const orbit::ForceModel& forces, const TargetOrbit& target, const RelativeState& relative,
                               double step_s);
  void advance(double);
  double time() const { return integrator_.time(); }
  double step_start() const { return integrator_.previous_time(); }
  FlightInstant at(double t_s) const;
  FlightInstant now() const;
  FlightState state_at(double t_s) const;
  // Goes on from `state` at t on a new grid (seven RKF7(8) starting steps again).
  void restart(double t_s, const FlightState& state);
  std::size_t steps() const { return steps_before_ + integrator_.steps(); }

 private:
  const orbit::ForceModel* forces_;
  integrate::AdamsBashforthMoulton8<N, FlightDerivative<N>> integrator_;
  std::size_t steps_before_ = 0;  // of the grids before the last restart
};

enum class DeformationMeasure { kAuto, kCentreDrift, kRevolutionSize };

// Δ̄ of (1.5) along a flight against a reference trajectory (its start and ρ*max), by either
// measure; update() after every step with the state and the target's orbital rate now and the
// target's positions before and after the step (the size criterion counts revolutions by them).
class DeformationTracker {
 public:
  DeformationTracker(DeformationMeasure measure, const RelativeState& reference_start, double rate_rad_s,
                     double reference_rho_max_m);
  double update(const RelativeState& now, double rate_rad_s, const Eigen::Vector3d& target_r_before,
                const Eigen::Vector3d& target_r_after);
  double value() const { return value_; }
  // Δ̄ by the centre drift at `now`, without changing the tracker.
  double centre_drift(const RelativeState& now, double rate_rad_s) const;

 private:
  DeformationMeasure measure_;
  Eigen::Vector2d centre0_;
  double rho_max_;
  double revolution_max_;
  double swept_ = 0;
  int revolutions_ = 0;
  double value_ = 0;
};

enum class FlightIntegrator { kRk4, kRkf78, kAdams8 };

struct PassiveFlightSettings {
  FlightIntegrator integrator = FlightIntegrator::kRk4;
  double step_s = 10;                 // RK4's and Adams's step; RKF7(8)'s first one
  double rel_tolerance = 1e-12;       // RKF7(8): per step, on every ECI coordinate
  double monitor_interval_s = 60;     // RKF7(8), Adams: (1.5), (1.6) checked at least this often
  // RKF7(8), Adams: keep checking (1.5), (1.6) after t* (max_deformation, region_exit_s); false
  // makes a flight run on to its cap (run_to_cap trials) cost only its steps.
  bool monitor_after_t_star = true;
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
