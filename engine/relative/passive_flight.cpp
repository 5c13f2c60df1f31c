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

FlightState FlightDerivative::operator()(double t, const FlightState& x) const {
  const environment::TwoBodyMoon* moon = forces->two_body_moon();
  FlightState d = FlightState::Zero();
  orbit::ForceModel::ThirdBodies bodies = forces->third_bodies(t, !moon);  // once for both
  if (moon) {
    bodies.moon_eci = x.segment<3>(12);
    d.segment<3>(12) = x.segment<3>(15);
    d.segment<3>(15) = -environment::kEarthMoonMu_m3_s2 * x.segment<3>(12) / std::pow(x.segment<3>(12).norm(), 3);
  }
  d.segment<3>(0) = x.segment<3>(3);
  d.segment<3>(3) = forces->acceleration(t, x.segment<3>(0), x.segment<3>(3), bodies);
  d.segment<3>(6) = x.segment<3>(9);
  d.segment<3>(9) = forces->acceleration(t, x.segment<3>(6), x.segment<3>(9), bodies);
  return d;
}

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
  y_ = integrate::rk4_step(FlightDerivative{forces_}, t_, y_, h);
  t_ += h;
  if (!y_.allFinite()) throw std::runtime_error("passive flight: the state became non-finite at t = " + std::to_string(t_) + " s");
}

frames::State TwoSpacecraftFlight::target() const { return {y_.segment<3>(0), y_.segment<3>(3)}; }
frames::State TwoSpacecraftFlight::inspector() const { return {y_.segment<3>(6), y_.segment<3>(9)}; }

RelativeState TwoSpacecraftFlight::relative() const {
  const frames::State s = frames::s1_orbital_frame(target()).from_parent(inspector());
  return {s.r, s.v};
}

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
}  // namespace

AdaptiveTwoSpacecraftFlight::AdaptiveTwoSpacecraftFlight(const orbit::ForceModel& forces, const TargetOrbit& target,
                                                         const RelativeState& relative, double rel_tolerance,
                                                         double first_step_s, double max_step_s)
    : integrator_(FlightDerivative{&forces}, 0, flight_start(forces, target, relative),
                  adaptive_settings(rel_tolerance, first_step_s, max_step_s)) {}

namespace {
// The last step's end, and an instant inside it, of either dense-output integrator.
template <class Integrator>
FlightInstant instant_at_end(const Integrator& i) {
  const FlightState& y = i.state();
  return flight_instant(i.time(), {y.segment<3>(0), y.segment<3>(3)}, {y.segment<3>(6), y.segment<3>(9)});
}
template <class Integrator>
FlightInstant instant_in_step(const Integrator& i, double t) {
  if (t >= i.time()) return instant_at_end(i);
  return interpolate_flight(t, i.previous_time(), i.previous_state(), i.previous_derivative(), i.time(), i.state(),
                            i.derivative());
}
}  // namespace

FlightInstant AdaptiveTwoSpacecraftFlight::now() const { return instant_at_end(integrator_); }
FlightInstant AdaptiveTwoSpacecraftFlight::at(double t) const { return instant_in_step(integrator_, t); }

MultistepTwoSpacecraftFlight::MultistepTwoSpacecraftFlight(const orbit::ForceModel& forces, const TargetOrbit& target,
                                                           const RelativeState& relative, double step_s)
    : integrator_(FlightDerivative{&forces}, 0, flight_start(forces, target, relative), step_s) {}

FlightInstant MultistepTwoSpacecraftFlight::now() const { return instant_at_end(integrator_); }
FlightInstant MultistepTwoSpacecraftFlight::at(double t) const { return instant_in_step(integrator_, t); }

FlightInstant interpolate_flight(double t, double t0, const FlightState& y0, const FlightState& d0, double t1,
                                 const FlightState& y1, const FlightState& d1) {
  const double h = t1 - t0;
  const integrate::HermiteQuintic target{t0, h, y0.segment<3>(0), y0.segment<3>(3), d0.segment<3>(3),
                                         y1.segment<3>(0), y1.segment<3>(3), d1.segment<3>(3)};
  const integrate::HermiteQuintic offset{t0, h,
                                         y0.segment<3>(6) - y0.segment<3>(0), y0.segment<3>(9) - y0.segment<3>(3),
                                         d0.segment<3>(9) - d0.segment<3>(3), y1.segment<3>(6) - y1.segment<3>(0),
                                         y1.segment<3>(9) - y1.segment<3>(3), d1.segment<3>(9) - d1.segment<3>(3)};
  frames::State target_now, offset_now;
  target.at(t, target_now.r, target_now.v);
  offset.at(t, offset_now.r, offset_now.v);
  // The OSK maps the inertial offset: rho = R dr, rho' = R dv - w x rho.
  const frames::RotatingFrame osk = frames::s1_orbital_frame(target_now);
  const Vector3d rho = osk.rotation * offset_now.r;
  const Vector3d rho_dot = osk.rotation * offset_now.v - osk.omega.cross(rho);
  return {t, target_now, {rho, rho_dot}, osk.omega.z()};
}

void TwoSpacecraftFlight::apply_impulse(const Vector3d& delta_rho_dot) {
  // rho' = M (dv - w x dr): an inertial velocity change δv changes rho' by M δv.
  y_.segment<3>(9) += frames::s1_orbital_frame(target()).rotation.transpose() * delta_rho_dot;
}

TargetPolar TwoSpacecraftFlight::target_polar() const {
  const frames::State t = target();
  const double r = t.r.norm();
  const double theta = kepler::elements_from_state({t.r, t.v}, forces_->mu()).arg_latitude_rad;
  return {r, t.r.dot(t.v) / r, theta, t.r.cross(t.v).norm() / (r * r)};
}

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

// Steps per target revolution at most: keeps the Hermite interpolant's error in the relative
// state ~1e-4 m on LEO (rho (n h)^6 / 46080 with n h = 2 pi / 24), far below any deformation
// threshold, whatever step the tolerance would allow.
constexpr double kMaxStepsPerRevolution = 24;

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
  const double a = (target.earth_radius_m + target.perigee_altitude_m) / (1 - target.eccentricity);
  const double period = 2 * constants::kPi * std::sqrt(a * a * a / mu);
  result.nominal = nominal_sizes(target_polar(target, mu), relative, mu, period, std::min(settings.step_s, 10.0));
  if (settings.integrator == FlightIntegrator::kRkf78) {
    if (!(settings.rel_tolerance > 0)) throw std::invalid_argument("passive flight needs a positive tolerance");
    return dense_passive_flight(AdaptiveTwoSpacecraftFlight(forces, target, relative, settings.rel_tolerance, settings.step_s,
                                                            period / kMaxStepsPerRevolution),
                                relative, settings, duration_s, sample_interval_s, stop_at_t_star, on_sample, std::move(result));
  }
  if (settings.integrator == FlightIntegrator::kAdams8) {
    return dense_passive_flight(MultistepTwoSpacecraftFlight(forces, target, relative, settings.step_s), relative, settings,
                                duration_s, sample_interval_s, stop_at_t_star, on_sample, std::move(result));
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
