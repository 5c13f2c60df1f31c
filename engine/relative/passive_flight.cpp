#include "engine/relative/passive_flight.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include <Eigen/Geometry>

#include "engine/core/constants.h"
#include "engine/integrate/rk4.h"
#include "engine/core/kepler.h"

namespace orbitlab::relative {

using Eigen::Vector3d;

double target_period_s(const TargetOrbit& target, double mu) {
  const double a = (target.earth_radius_m + target.perigee_altitude_m) / (1 - target.eccentricity);
  return 2 * constants::kPi * std::sqrt(a * a * a / mu);
}

TargetPolar target_polar_of(const frames::State& t, double mu) {
  const double r = t.r.norm();
  const double theta = kepler::elements_from_state({t.r, t.v}, mu).arg_latitude_rad;
  return {r, t.r.dot(t.v) / r, theta, t.r.cross(t.v).norm() / (r * r)};
}

NominalSizes nominal_sizes(const TargetPolar& target, const RelativeState& relative, double mu,
                           double period_s, double step_s) {
  CentralFieldState s = central_field_state(target, relative);
  const auto f = [mu](double, const CentralFieldState& y) { return central_field_derivative(y, mu); };
  NominalSizes sizes{relative.rho_m.norm(), relative.rho_m.norm(), 0};
  for (double t = 0; t < period_s;) {
    const double h = std::min(step_s, period_s - t);
    s = integrate::rk4_step(f, t, s, h);
    t += h;
    const double d = s.head<3>().norm();
    sizes.rho_max_m = std::max(sizes.rho_max_m, d);
    sizes.rho_min_m = std::min(sizes.rho_min_m, d);
  }
  sizes.closure_m = (s.head<3>() - relative.rho_m).norm();
  return sizes;
}

Eigen::Vector2d ellipse_centre(const RelativeState& rel, double n) {
  const Vector3d& p = rel.rho_m;
  const Vector3d& v = rel.rho_dot_m_s;
  return {4 * p.x() + 2 * v.y() / n, p.y() - 2 * v.x() / n};
}

template <int N>
FlightStateOf<N> FlightDerivative<N>::operator()(double t, const FlightStateOf<N>& x) const {
  const environment::TwoBodyMoon* moon = forces->two_body_moon();
  FlightStateOf<N> d = FlightStateOf<N>::Zero();
  orbit::ForceModel::ThirdBodies bodies = forces->third_bodies(t, !moon);  // once for both
  if constexpr (N == 18) {
    if (moon) {
      bodies.moon_eci = x.template segment<3>(12);
      d.template segment<3>(12) = x.template segment<3>(15);
      d.template segment<3>(15) =
          -environment::kEarthMoonMu_m3_s2 * x.template segment<3>(12) / std::pow(x.template segment<3>(12).norm(), 3);
    }
  }
  d.template segment<3>(0) = x.template segment<3>(3);
  d.template segment<3>(3) = forces->acceleration(t, x.template segment<3>(0), x.template segment<3>(3), bodies);
  d.template segment<3>(6) = x.template segment<3>(9);
  d.template segment<3>(9) = forces->acceleration(t, x.template segment<3>(6), x.template segment<3>(9), bodies);
  return d;
}
template struct FlightDerivative<12>;
template struct FlightDerivative<18>;

FlightState flight_start(const orbit::ForceModel& forces, const TargetOrbit& target, const RelativeState& relative) {
  FlightState y = FlightState::Zero();
  const frames::State t0 = target_eci(target, forces.mu());
  const frames::State c0 = inspector_eci(t0, relative);
  y.head<12>() << t0.r, t0.v, c0.r, c0.v;
  if (const environment::TwoBodyMoon* moon = forces.two_body_moon()) {
    const kepler::CartesianState m = moon->state_eci(forces.tt_at(0));
    y.tail<6>() << m.r_m, m.v_m_s;
  }
  return y;
}

TwoSpacecraftFlight::TwoSpacecraftFlight(const orbit::ForceModel& forces, const TargetOrbit& target,
                                         const RelativeState& relative)
    : forces_(&forces), y_(flight_start(forces, target, relative)) {}

void TwoSpacecraftFlight::step(double h) {
  y_ = integrate::rk4_step(FlightDerivative<18>{forces_}, t_, y_, h);
  t_ += h;
  if (!y_.allFinite()) throw std::runtime_error("passive flight: the state became non-finite at t = " + std::to_string(t_) + " s");
}

frames::State TwoSpacecraftFlight::target() const { return {y_.segment<3>(0), y_.segment<3>(3)}; }
frames::State TwoSpacecraftFlight::inspector() const { return {y_.segment<3>(6), y_.segment<3>(9)}; }

RelativeState TwoSpacecraftFlight::relative() const { return relative_in_osk(target(), inspector()); }

// relative_in_osk with the frame's rate, which the frame has already computed.
FlightInstant flight_instant(double t, const frames::State& target, const frames::State& inspector) {
  const frames::RotatingFrame osk = frames::s1_orbital_frame(target);
  const frames::State s = osk.from_parent(inspector);
  return {t, target, {s.r, s.v}, osk.omega.z()};
}

namespace {
integrate::EmbeddedRk78Settings adaptive_settings(double rel_tolerance, double first_step_s, double max_step_s) {
  integrate::EmbeddedRk78Settings s;
  s.rel_tolerance = rel_tolerance;
  s.abs_tolerance = 1e-9;  // metres and m/s: below what the relative one asks of a LEO state
  s.initial_step = first_step_s;
  s.max_step = max_step_s;
  return s;
}

// The flight's first N coordinates (the Moon's last six only when N = 18, which the force model
// must then have).
template <int N>
FlightStateOf<N> flight_start_of(const orbit::ForceModel& forces, const TargetOrbit& target, const RelativeState& relative) {
  if (N < 18 && forces.two_body_moon()) throw std::invalid_argument("a flight with the two-body Moon needs its 18 coordinates");
  return flight_start(forces, target, relative).head<N>();
}
template <int N>
FlightState whole(const FlightStateOf<N>& y) {
  FlightState w = FlightState::Zero();
  w.head<N>() = y;
  return w;
}

// The last step's end, and an instant inside it, of either dense-output integrator.
template <class Integrator>
FlightInstant instant_at_end(const Integrator& i) {
  const auto& y = i.state();
  return flight_instant(i.time(), {y.template segment<3>(0), y.template segment<3>(3)},
                        {y.template segment<3>(6), y.template segment<3>(9)});
}
template <class Integrator>
FlightInstant instant_in_step(const Integrator& i, double t) {
  if (t >= i.time()) return instant_at_end(i);
  return interpolate_flight(t, i.previous_time(), i.previous_state(), i.previous_derivative(), i.time(), i.state(),
                            i.derivative());
}
}  // namespace

template <int N>
AdaptiveTwoSpacecraftFlight<N>::AdaptiveTwoSpacecraftFlight(const orbit::ForceModel& forces, const TargetOrbit& target,
                                                            const RelativeState& relative, double rel_tolerance,
                                                            double first_step_s, double max_step_s)
    : forces_(&forces),
      integrator_(FlightDerivative<N>{&forces}, 0, flight_start_of<N>(forces, target, relative),
                  adaptive_settings(rel_tolerance, first_step_s, max_step_s)),
      settings_(adaptive_settings(rel_tolerance, first_step_s, max_step_s)) {}

template <int N>
FlightInstant AdaptiveTwoSpacecraftFlight<N>::now() const { return instant_at_end(integrator_); }
template <int N>
FlightInstant AdaptiveTwoSpacecraftFlight<N>::at(double t) const { return instant_in_step(integrator_, t); }

// Stepped to, not interpolated: on RKF7(8)'s long steps (up to a 24th of a revolution) the
// interpolant is off by centimetres in each spacecraft's absolute position, which a restart
// would keep (the relative state alone is interpolated well).
template <int N>
FlightState AdaptiveTwoSpacecraftFlight<N>::state_at(double t) const {
  if (t >= integrator_.time()) return whole<N>(integrator_.state());
  if (t <= integrator_.previous_time()) return whole<N>(integrator_.previous_state());
  integrate::EmbeddedRk78Settings s = settings_;
  s.initial_step = t - integrator_.previous_time();
  integrate::EmbeddedRk78<N, FlightDerivative<N>> to_t(FlightDerivative<N>{forces_}, integrator_.previous_time(),
                                                       integrator_.previous_state(), s);
  while (to_t.time() < t) to_t.step(t);
  return whole<N>(to_t.state());
}

template <int N>
void AdaptiveTwoSpacecraftFlight<N>::restart(double t, const FlightState& y) {
  integrate::EmbeddedRk78Settings s = settings_;
  s.initial_step = std::min(integrator_.next_step(), s.max_step);
  steps_before_ += integrator_.accepted_steps();
  integrator_ = integrate::EmbeddedRk78<N, FlightDerivative<N>>(FlightDerivative<N>{forces_}, t, y.head<N>(), s);
}

template <int N>
MultistepTwoSpacecraftFlight<N>::MultistepTwoSpacecraftFlight(const orbit::ForceModel& forces, const TargetOrbit& target,
                                                              const RelativeState& relative, double step_s)
    : forces_(&forces), integrator_(FlightDerivative<N>{&forces}, 0, flight_start_of<N>(forces, target, relative), step_s) {}

template <int N>
void MultistepTwoSpacecraftFlight<N>::advance(double) {
  integrator_.step();
  if (!integrator_.state().allFinite()) {
    throw std::runtime_error("passive flight: the state became non-finite at t = " + std::to_string(integrator_.time()) + " s");
  }
}

template <int N>
FlightInstant MultistepTwoSpacecraftFlight<N>::now() const { return instant_at_end(integrator_); }
template <int N>
FlightInstant MultistepTwoSpacecraftFlight<N>::at(double t) const { return instant_in_step(integrator_, t); }
template <int N>
FlightState MultistepTwoSpacecraftFlight<N>::state_at(double t) const {
  const auto& i = integrator_;
  if (t >= i.time()) return whole<N>(i.state());
  return interpolate_state(t, i.previous_time(), i.previous_state(), i.previous_derivative(), i.time(), i.state(),
                           i.derivative());
}

template <int N>
void MultistepTwoSpacecraftFlight<N>::restart(double t, const FlightState& y) {
  steps_before_ += integrator_.steps();
  integrator_ = integrate::AdamsBashforthMoulton8<N, FlightDerivative<N>>(FlightDerivative<N>{forces_}, t, y.head<N>(),
                                                                          integrator_.step_size());
}

template class AdaptiveTwoSpacecraftFlight<12>;
template class AdaptiveTwoSpacecraftFlight<18>;
template class MultistepTwoSpacecraftFlight<12>;
template class MultistepTwoSpacecraftFlight<18>;

namespace {
// A step's quintic Hermite interpolant of the body whose position starts at index `at` of the
// state, and of the inspector's offset from the target.
template <int N>
integrate::HermiteQuintic body_motion(int at, double t0, double h, const FlightStateOf<N>& y0, const FlightStateOf<N>& d0,
                                      const FlightStateOf<N>& y1, const FlightStateOf<N>& d1) {
  return {t0, h, y0.template segment<3>(at), y0.template segment<3>(at + 3), d0.template segment<3>(at + 3),
          y1.template segment<3>(at), y1.template segment<3>(at + 3), d1.template segment<3>(at + 3)};
}
template <int N>
integrate::HermiteQuintic offset_motion(double t0, double h, const FlightStateOf<N>& y0, const FlightStateOf<N>& d0,
                                        const FlightStateOf<N>& y1, const FlightStateOf<N>& d1) {
  return {t0,
          h,
          y0.template segment<3>(6) - y0.template segment<3>(0),
          y0.template segment<3>(9) - y0.template segment<3>(3),
          d0.template segment<3>(9) - d0.template segment<3>(3),
          y1.template segment<3>(6) - y1.template segment<3>(0),
          y1.template segment<3>(9) - y1.template segment<3>(3),
          d1.template segment<3>(9) - d1.template segment<3>(3)};
}
}  // namespace

template <int N>
FlightInstant interpolate_flight(double t, double t0, const FlightStateOf<N>& y0, const FlightStateOf<N>& d0, double t1,
                                 const FlightStateOf<N>& y1, const FlightStateOf<N>& d1) {
  frames::State target_now, offset_now;
  body_motion<N>(0, t0, t1 - t0, y0, d0, y1, d1).at(t, target_now.r, target_now.v);
  offset_motion<N>(t0, t1 - t0, y0, d0, y1, d1).at(t, offset_now.r, offset_now.v);
  // The OSK maps the inertial offset: rho = R dr, rho' = R dv - w x rho.
  const frames::RotatingFrame osk = frames::s1_orbital_frame(target_now);
  const Vector3d rho = osk.rotation * offset_now.r;
  const Vector3d rho_dot = osk.rotation * offset_now.v - osk.omega.cross(rho);
  return {t, target_now, {rho, rho_dot}, osk.omega.z()};
}

template <int N>
FlightState interpolate_state(double t, double t0, const FlightStateOf<N>& y0, const FlightStateOf<N>& d0, double t1,
                              const FlightStateOf<N>& y1, const FlightStateOf<N>& d1) {
  const double h = t1 - t0;
  FlightState y = FlightState::Zero();
  Vector3d r, v;
  for (int body = 0; body < N; body += 12) {  // the target, and the Moon when it is flown
    body_motion<N>(body, t0, h, y0, d0, y1, d1).at(t, r, v);
    y.segment<3>(body) = r;
    y.segment<3>(body + 3) = v;
  }
  offset_motion<N>(t0, h, y0, d0, y1, d1).at(t, r, v);
  y.segment<3>(6) = y.segment<3>(0) + r;
  y.segment<3>(9) = y.segment<3>(3) + v;
  return y;
}

template FlightInstant interpolate_flight<12>(double, double, const FlightStateOf<12>&, const FlightStateOf<12>&, double,
                                              const FlightStateOf<12>&, const FlightStateOf<12>&);
template FlightInstant interpolate_flight<18>(double, double, const FlightStateOf<18>&, const FlightStateOf<18>&, double,
                                              const FlightStateOf<18>&, const FlightStateOf<18>&);
template FlightState interpolate_state<12>(double, double, const FlightStateOf<12>&, const FlightStateOf<12>&, double,
                                           const FlightStateOf<12>&, const FlightStateOf<12>&);
template FlightState interpolate_state<18>(double, double, const FlightStateOf<18>&, const FlightStateOf<18>&, double,
                                           const FlightStateOf<18>&, const FlightStateOf<18>&);

void apply_impulse(FlightState& y, const Vector3d& delta_rho_dot) {
  // rho' = M (dv - w x dr): an inertial velocity change δv changes rho' by M δv.
  const frames::State target{y.segment<3>(0), y.segment<3>(3)};
  y.segment<3>(9) += frames::s1_orbital_frame(target).rotation.transpose() * delta_rho_dot;
}

void TwoSpacecraftFlight::apply_impulse(const Vector3d& delta_rho_dot) { relative::apply_impulse(y_, delta_rho_dot); }


DeformationTracker::DeformationTracker(DeformationMeasure measure, const RelativeState& start, double rate,
                                       double rho_max)
    : measure_(measure), centre0_(ellipse_centre(start, rate)), rho_max_(rho_max), revolution_max_(start.rho_m.norm()) {}

double DeformationTracker::centre_drift(const RelativeState& now, double rate) const {
  return (ellipse_centre(now, rate) - centre0_).norm() / rho_max_;
}

double DeformationTracker::update(const RelativeState& now, double rate, const Vector3d& r_before, const Vector3d& r_after) {
  if (measure_ == DeformationMeasure::kCentreDrift) return value_ = centre_drift(now, rate);
  const double distance = now.rho_m.norm();
  revolution_max_ = std::max(revolution_max_, distance);
  swept_ += std::atan2(r_before.cross(r_after).norm(), r_before.dot(r_after));
  if (swept_ >= 2 * constants::kPi * (revolutions_ + 1)) {
    ++revolutions_;
    value_ = std::abs(revolution_max_ - rho_max_) / rho_max_;
    revolution_max_ = distance;
  }
  return value_;
}

namespace {


// run_passive_flight with dense output (RKF7(8) or Adams): (1.5) and (1.6) are checked at every
// step's end, at equal parts of a step longer than the monitor interval and at the sample
// times; t* by bisection on the interpolant. A step may end past the duration (Adams): its
// instants stop there.
template <class Flight>
PassiveFlightResult dense_passive_flight(Flight flight, const RelativeState& relative, const PassiveFlightSettings& settings,
                                         double duration_s, double sample_interval_s, bool stop_at_t_star,
                                         const std::function<bool(const PassiveSample&)>& on_sample,
                                         PassiveFlightResult result) {
  if (!(settings.monitor_interval_s > 0)) throw std::invalid_argument("passive flight needs a positive monitor interval");
  const double rho_max = result.nominal.rho_max_m;
  const double region_low = settings.region_min_factor * result.nominal.rho_min_m;
  const double region_high = settings.region_max_factor * rho_max;
  FlightInstant last = flight.now();
  DeformationTracker tracker(result.measure, relative, last.rate_rad_s, rho_max);
  double deformation = 0;
  if (!on_sample({0, relative, relative.rho_m.norm(), 0})) {
    result.stopped = true;
    return result;
  }
  const auto stop = [&](double t) {
    result.stopped = true;
    result.duration_s = t;
    return result;
  };
  double next_sample = std::min(sample_interval_s, duration_s);
  while (flight.time() < duration_s) {
    flight.advance(duration_s);
    const double step_end = std::min(flight.time(), duration_s);
    // The step's end, and equal parts of a step longer than the monitor interval.
    const double step_start = flight.step_start(), step = flight.time() - step_start;
    const int parts = std::max(1, static_cast<int>(std::ceil(step / settings.monitor_interval_s - 1e-9)));
    int part = 1;
    double next_monitor = parts == 1 ? flight.time() : step_start + step / parts;
    while (true) {  // this step's instants in order, its end last
      const bool monitoring = settings.monitor_after_t_star || !result.t_star_s;
      double t = std::min(step_end, next_sample);
      if (monitoring) t = std::min(t, next_monitor);
      const bool is_sample = t == next_sample;
      if (!monitoring && !is_sample) break;
      const FlightInstant now = flight.at(t);
      if (monitoring) {
        deformation = tracker.update(now.relative, now.rate_rad_s, last.target.r, now.target.r);
        if (!result.t_star_s && deformation > settings.threshold) {
          if (result.measure == DeformationMeasure::kCentreDrift) {
            // Δ̄ rose through the threshold between the last instant and this one, both in this
            // step: bisection on the interpolant.
            double lo = last.t_s, hi = t;
            for (int k = 0; k < 48 && hi - lo > 1e-6; ++k) {
              const double mid = 0.5 * (lo + hi);
              const FlightInstant probe = flight.at(mid);
              (tracker.centre_drift(probe.relative, probe.rate_rad_s) > settings.threshold ? hi : lo) = mid;
            }
            result.t_star_s = 0.5 * (lo + hi);
          } else {
            result.t_star_s = t;  // known at the revolution's end
          }
        }
        result.max_deformation = std::max(result.max_deformation, deformation);
        const double distance = now.relative.rho_m.norm();
        if (!result.region_exit_s && (distance < region_low || distance > region_high)) result.region_exit_s = t;
        last = now;
        if (t == next_monitor) next_monitor = ++part >= parts ? flight.time() : step_start + part * step / parts;
      }
      const bool done = stop_at_t_star && result.t_star_s.has_value();
      if (is_sample || done) {
        if (!on_sample({t, now.relative, now.relative.rho_m.norm(), deformation})) return stop(t);
        if (is_sample) next_sample = std::min(next_sample + sample_interval_s, duration_s);
      }
      if (done) {
        result.duration_s = t;
        return result;
      }
      if (t == step_end) break;
    }
  }
  result.duration_s = duration_s;
  return result;
}

}  // namespace

PassiveFlightResult run_passive_flight(const orbit::ForceModel& forces, const TargetOrbit& target,
                                       const RelativeState& relative, const PassiveFlightSettings& settings,
                                       double duration_s, double sample_interval_s, bool stop_at_t_star,
                                       const std::function<bool(const PassiveSample&)>& on_sample) {
  if (!(settings.step_s > 0) || !(sample_interval_s > 0) || !(duration_s > 0)) {
    throw std::invalid_argument("passive flight needs positive step, sample interval and duration");
  }
  const double mu = forces.mu();
  PassiveFlightResult result;
  result.measure = settings.measure == DeformationMeasure::kAuto
                       ? (target.eccentricity < 0.1 ? DeformationMeasure::kCentreDrift : DeformationMeasure::kRevolutionSize)
                       : settings.measure;
  const double period = target_period_s(target, mu);
  result.nominal = nominal_sizes(target_polar(target, mu), relative, mu, period, std::min(settings.step_s, 10.0));
  const auto dense = [&](auto flight) {
    return dense_passive_flight(std::move(flight), relative, settings, duration_s, sample_interval_s, stop_at_t_star, on_sample,
                                std::move(result));
  };
  const bool moon = forces.two_body_moon() != nullptr;  // 18 coordinates with it, 12 without
  if (settings.integrator == FlightIntegrator::kRkf78) {
    if (!(settings.rel_tolerance > 0)) throw std::invalid_argument("passive flight needs a positive tolerance");
    const double max_step = period / kMaxFlightStepsPerRevolution;
    if (moon) return dense(AdaptiveTwoSpacecraftFlight<18>(forces, target, relative, settings.rel_tolerance, settings.step_s, max_step));
    return dense(AdaptiveTwoSpacecraftFlight<12>(forces, target, relative, settings.rel_tolerance, settings.step_s, max_step));
  }
  if (settings.integrator == FlightIntegrator::kAdams8) {
    if (moon) return dense(MultistepTwoSpacecraftFlight<18>(forces, target, relative, settings.step_s));
    return dense(MultistepTwoSpacecraftFlight<12>(forces, target, relative, settings.step_s));
  }

  TwoSpacecraftFlight flight(forces, target, relative);
  const double rho_max = result.nominal.rho_max_m;
  const double region_low = settings.region_min_factor * result.nominal.rho_min_m;
  const double region_high = settings.region_max_factor * rho_max;
  DeformationTracker tracker(result.measure, relative, frames::s1_orbital_frame(flight.target()).omega.z(), rho_max);
  double deformation = 0;

  const auto sample_at = [&](double t, const RelativeState& rel) {
    return PassiveSample{t, rel, rel.rho_m.norm(), deformation};
  };
  if (!on_sample(sample_at(0, relative))) {
    result.stopped = true;
    return result;
  }
  double t = 0, next_sample = std::min(sample_interval_s, duration_s);
  while (t < duration_s) {
    const double h = std::min(settings.step_s, next_sample - t);
    const Vector3d r_before = flight.target().r;
    flight.step(h);
    const double t_before = t;
    t = (h == next_sample - t) ? next_sample : t + h;

    const frames::RotatingFrame osk = frames::s1_orbital_frame(flight.target());  // once per step
    const frames::State in_osk = osk.from_parent(flight.inspector());
    const RelativeState rel{in_osk.r, in_osk.v};
    const double distance = rel.rho_m.norm();
    const double previous = deformation;
    deformation = tracker.update(rel, osk.omega.z(), r_before, flight.target().r);
    if (!result.t_star_s && deformation > settings.threshold) {
      // Between steps for the centre drift; the size criterion is known at a revolution's end.
      result.t_star_s = result.measure == DeformationMeasure::kCentreDrift
                            ? t_before + (settings.threshold - previous) / (deformation - previous) * (t - t_before)
                            : t;
    }
    result.max_deformation = std::max(result.max_deformation, deformation);
    if (!result.region_exit_s && (distance < region_low || distance > region_high)) result.region_exit_s = t;

    const bool done = stop_at_t_star && result.t_star_s.has_value();
    if (t == next_sample || done || t >= duration_s) {
      if (!on_sample(sample_at(t, rel))) {
        result.stopped = true;
        result.duration_s = t;
        return result;
      }
      next_sample = std::min(next_sample + sample_interval_s, duration_s);
    }
    if (done) break;
  }
  result.duration_s = t;
  return result;
}

}  // namespace orbitlab::relative
