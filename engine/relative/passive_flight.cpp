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

TwoSpacecraftFlight::TwoSpacecraftFlight(const orbit::ForceModel& forces, const TargetOrbit& target,
                                         const RelativeState& relative)
    : forces_(&forces) {
  const frames::State t0 = target_eci(target, forces.mu());
  const frames::State c0 = inspector_eci(t0, relative);
  y_.head<12>() << t0.r, t0.v, c0.r, c0.v;
  if (const environment::TwoBodyMoon* moon = forces.two_body_moon()) {
    const kepler::CartesianState m = moon->state_eci(forces.tt_at(0));
    y_.tail<6>() << m.r_m, m.v_m_s;
  }
}

void TwoSpacecraftFlight::step(double h) {
  const orbit::ForceModel& forces = *forces_;
  const environment::TwoBodyMoon* moon = forces.two_body_moon();
  const auto f = [&forces, moon](double t, const State& x) {
    State d = State::Zero();
    orbit::ForceModel::ThirdBodies bodies = forces.third_bodies(t, !moon);  // once for both
    if (moon) {
      bodies.moon_eci = x.segment<3>(12);
      d.segment<3>(12) = x.segment<3>(15);
      d.segment<3>(15) = -environment::kEarthMoonMu_m3_s2 * x.segment<3>(12) / std::pow(x.segment<3>(12).norm(), 3);
    }
    d.segment<3>(0) = x.segment<3>(3);
    d.segment<3>(3) = forces.acceleration(t, x.segment<3>(0), x.segment<3>(3), bodies);
    d.segment<3>(6) = x.segment<3>(9);
    d.segment<3>(9) = forces.acceleration(t, x.segment<3>(6), x.segment<3>(9), bodies);
    return d;
  };
  y_ = integrate::rk4_step(f, t_, y_, h);
  t_ += h;
  if (!y_.allFinite()) throw std::runtime_error("passive flight: the state became non-finite at t = " + std::to_string(t_) + " s");
}

frames::State TwoSpacecraftFlight::target() const { return {y_.segment<3>(0), y_.segment<3>(3)}; }
frames::State TwoSpacecraftFlight::inspector() const { return {y_.segment<3>(6), y_.segment<3>(9)}; }

RelativeState TwoSpacecraftFlight::relative() const {
  const frames::State s = frames::s1_orbital_frame(target()).from_parent(inspector());
  return {s.r, s.v};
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

double DeformationTracker::update(const RelativeState& now, double rate, const Vector3d& r_before, const Vector3d& r_after) {
  if (measure_ == DeformationMeasure::kCentreDrift) return value_ = (ellipse_centre(now, rate) - centre0_).norm() / rho_max_;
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
