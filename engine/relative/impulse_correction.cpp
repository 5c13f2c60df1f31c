#include "engine/relative/impulse_correction.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>

#include "engine/core/constants.h"

namespace orbitlab::relative {

using Eigen::Vector3d;

std::string to_string(MaintenanceEnd end) {
  switch (end) {
    case MaintenanceEnd::kDuration: return "mission time";
    case MaintenanceEnd::kImpulses: return "impulse count";
    case MaintenanceEnd::kBudget: return "delta-V budget";
    case MaintenanceEnd::kKeepOut: return "keep-out sphere";
    case MaintenanceEnd::kNoCandidate: return "no osculating trajectory";
  }
  return "?";
}

namespace {

constexpr double kTwoPi = 2 * constants::kPi;

double wrap_pi(double a) { return std::remainder(a, kTwoPi); }

// The extreme distances over one revolution (1.1) from `state`, for the target as it is now.
NominalSizes sizes_from(const TargetPolar& p, const RelativeState& state, double mu, double step_s) {
  const double v2 = p.r_dot_m_s * p.r_dot_m_s + std::pow(p.r_m * p.theta_dot_rad_s, 2);
  const double a = 1 / (2 / p.r_m - v2 / mu);
  return nominal_sizes(p, state, mu, kTwoPi * std::sqrt(a * a * a / mu), std::min(step_s, 10.0));
}

struct Candidate {
  TwoSpacecraftFlight flight;  // at the crossing, before the impulse
  int point;
  double theta;                // in [0, 2 pi)
  double theta_unwrapped;
  Vector3d delta_v;
  NominalSizes sizes;
};

}  // namespace

MaintenanceResult run_impulse_maintenance(const orbit::ForceModel& forces, const TargetOrbit& target,
                                          const RelativeState& relative, const CorrectionSettings& s,
                                          double sample_interval_s,
                                          const std::function<bool(const PassiveSample&)>& on_sample) {
  const double mu = forces.mu();
  const double h = s.flight.step_s;
  if (!(h > 0) || !(s.duration_s > 0)) throw std::invalid_argument("impulse maintenance needs a positive step and duration");
  const std::vector<double> critical = critical_arguments_of_latitude(target.inclination_rad);
  if (s.points == CorrectionPoints::kCriticalArguments && critical.size() != 4) {
    throw std::invalid_argument("impulse maintenance at theta_0* needs the four roots of (2.12): i in [35.26, 144.74] deg");
  }
  const DeformationMeasure measure =
      s.flight.measure == DeformationMeasure::kAuto
          ? (target.eccentricity < 0.1 ? DeformationMeasure::kCentreDrift : DeformationMeasure::kRevolutionSize)
          : s.flight.measure;

  MaintenanceResult result;
  TwoSpacecraftFlight flight(forces, target, relative);
  result.nominal = sizes_from(flight.target_polar(), relative, mu, h);
  const auto rate_now = [](const TwoSpacecraftFlight& f) { return frames::s1_orbital_frame(f.target()).omega.z(); };
  const Eigen::Vector2d nominal_centre = ellipse_centre(relative, rate_now(flight));
  // The geometric events of points A-D: zero crossings of this function of the relative position.
  const auto event_function = [&](const TwoSpacecraftFlight& f) {
    const Vector3d r = f.relative().rho_m;
    if (s.points == CorrectionPoints::kLocalVertical) return r.y();
    const double u = (r.x() - nominal_centre.x()) / result.nominal.rho_min_m;
    const double v = (r.y() - nominal_centre.y()) / result.nominal.rho_max_m;
    return u * u + v * v - 1;  // < 0 inside the nominal
  };
  DeformationTracker tracker(measure, relative, rate_now(flight), result.nominal.rho_max_m);
  double theta = flight.target_polar().theta_rad;  // unwrapped along the flight
  double t_reference = 0;                          // the last impulse (or the start)
  double next_sample = 0;

  // Samples are held back while the candidates of a revolution are explored: only those up to
  // the chosen impulse belong to the flight.
  std::vector<PassiveSample> pending;
  const auto flush = [&](double up_to) {
    for (const PassiveSample& p : pending) {
      if (p.t_s > up_to + 1e-9) break;
      if (on_sample && !on_sample(p)) return false;
    }
    pending.clear();
    return true;
  };
  const auto maybe_sample = [&](const TwoSpacecraftFlight& f, double deformation) {
    if (!(sample_interval_s > 0) || f.time() + 1e-9 < next_sample) return;
    const RelativeState rel = f.relative();
    pending.push_back({f.time(), rel, rel.rho_m.norm(), deformation});
    next_sample += sample_interval_s;
  };
  maybe_sample(flight, 0);

  // One step (shortened to land on `stop_theta` when the target crosses it), with the
  // deformation, the keep-out check and the unwrapped argument of latitude.
  bool inside_keep_out = false;
  const auto advance = [&](TwoSpacecraftFlight& f, DeformationTracker& d, double& th, double stop_theta) {
    const TargetPolar p = f.target_polar();
    double step = std::min(h, s.duration_s - f.time());
    const Vector3d r_before = f.target().r;
    if (stop_theta - th < p.theta_dot_rad_s * step) {
      // Land on stop_theta: a step from the rate, then secant corrections of its length.
      const TwoSpacecraftFlight start = f;
      step = (stop_theta - th) / p.theta_dot_rad_s;
      for (int k = 0; k < 4; ++k) {
        f = start;
        f.step(step);
        const double swept = wrap_pi(f.target_polar().theta_rad - p.theta_rad);
        if (std::abs(th + swept - stop_theta) < 1e-11 || swept <= 0) break;
        step *= (stop_theta - th) / swept;
      }
    } else {
      f.step(step);
    }
    const TargetPolar q = f.target_polar();
    th += wrap_pi(q.theta_rad - p.theta_rad);
    const RelativeState rel = f.relative();
    if (s.keep_out_m > 0 && rel.rho_m.norm() < s.keep_out_m) inside_keep_out = true;
    return d.update(rel, rate_now(f), r_before, f.target().r);
  };

  while (true) {
    // 1. Passive flight until (1.5) breaks (or the stretch's cap); its length is the t* of the
    // last correction (or the initial one).
    double deformation = tracker.value();
    const double stretch_end = s.max_passive_s ? std::min(s.duration_s, t_reference + *s.max_passive_s) : s.duration_s;
    const auto outside_region = [&] {
      if (!s.region_trigger) return false;
      const double d = flight.relative().rho_m.norm();
      return d < s.flight.region_min_factor * result.nominal.rho_min_m || d > s.flight.region_max_factor * result.nominal.rho_max_m;
    };
    while (flight.time() < stretch_end && deformation <= s.flight.threshold && !inside_keep_out && !outside_region()) {
      deformation = advance(flight, tracker, theta, std::numeric_limits<double>::infinity());
      maybe_sample(flight, deformation);
    }
    const double t_star = flight.time() - t_reference;
    if (result.corrections.empty()) {
      result.initial_t_star_s = t_star;
    } else {
      result.corrections.back().t_star_s = t_star;
      result.total_t_star_s += t_star;
    }
    if (inside_keep_out || flight.time() >= s.duration_s) break;
    if (static_cast<int>(result.corrections.size()) >= s.max_impulses) {
      result.end = MaintenanceEnd::kImpulses;
      break;
    }

    // 2. The candidates of the next revolution, in the order they come.
    std::vector<Candidate> candidates;
    TwoSpacecraftFlight explorer = flight;
    DeformationTracker explorer_tracker = tracker;
    double explorer_theta = theta;
    // The correction a point would get: onto the osculating trajectory (2.8), or the fixed impulse.
    const auto consider = [&](const TwoSpacecraftFlight& at, int point, double theta_unwrapped) {
      const TargetPolar p = at.target_polar();
      const RelativeState b = at.relative();
      RelativeState after = b;
      try {
        if (s.fixed_magnitude_m_s) {
          after.rho_dot_m_s.x() += *s.fixed_magnitude_m_s;  // along the local vertical (zenith)
        } else {
          double perturbing = 0;
          if (s.match_field_energy) {
            // U - mu/r at each spacecraft: energy_integral(t, r, 0) = -U.
            const Vector3d r_i = at.inspector().r, r_t = at.target().r;
            perturbing = (-forces.energy_integral(at.time(), r_i, Vector3d::Zero()) - mu / r_i.norm()) -
                         (-forces.energy_integral(at.time(), r_t, Vector3d::Zero()) - mu / r_t.norm());
          }
          after.rho_dot_m_s = energy_matched_velocity(p, b.rho_m, b.rho_dot_m_s.z(), mu, perturbing);  // (2.8)
        }
      } catch (const std::domain_error&) {
        return;  // no energy-matched velocity through this point
      }
      candidates.push_back({at, point, p.theta_rad, theta_unwrapped, after.rho_dot_m_s - b.rho_dot_m_s, sizes_from(p, after, mu, h)});
    };
    if (s.points == CorrectionPoints::kCriticalArguments) {
      std::vector<std::pair<double, int>> crossings;  // the four θ0* after now
      for (int k = 0; k < 4; ++k) {
        double at = critical[k] + kTwoPi * std::floor(theta / kTwoPi);
        while (at <= theta + 1e-9) at += kTwoPi;
        crossings.push_back({at, k + 1});
      }
      std::sort(crossings.begin(), crossings.end());
      for (const auto& [at, point] : crossings) {
        while (explorer_theta < at - 1e-10 && explorer.time() < s.duration_s && !inside_keep_out) {
          const double d = advance(explorer, explorer_tracker, explorer_theta, at);
          maybe_sample(explorer, d);
        }
        if (explorer.time() >= s.duration_s || inside_keep_out) break;
        if (s.fixed_point && *s.fixed_point != point) continue;
        explorer_theta = at;  // landed on it (to within the last shortened step)
        consider(explorer, point, at);
        if (s.fixed_point && !candidates.empty()) break;
      }
    } else {
      // A, B or C, D: the zero crossings of the event function over one revolution, each located
      // by bisection of the step that contains it (to 1 ms).
      const double end_theta = theta + kTwoPi;
      double g_previous = event_function(explorer);
      while (explorer_theta < end_theta && explorer.time() < s.duration_s && !inside_keep_out) {
        const TwoSpacecraftFlight before = explorer;
        const double theta_before = explorer_theta;
        const double d = advance(explorer, explorer_tracker, explorer_theta, end_theta);
        const double g_now = event_function(explorer);
        if ((g_previous < 0) != (g_now < 0)) {
          double lo = 0, hi = explorer.time() - before.time();
          TwoSpacecraftFlight at = explorer;
          while (hi - lo > 1e-3) {
            TwoSpacecraftFlight probe = before;
            probe.step(0.5 * (lo + hi));
            if ((event_function(probe) < 0) != (g_previous < 0)) {
              hi = 0.5 * (lo + hi);
              at = probe;
            } else {
              lo = 0.5 * (lo + hi);
            }
          }
          const int point = s.points == CorrectionPoints::kLocalVertical ? (at.relative().rho_m.x() >= 0 ? 1 : 2)
                                                                          : (g_previous > 0 ? 1 : 2);
          if (!s.fixed_point || *s.fixed_point == point) {
            consider(at, point, theta_before + wrap_pi(at.target_polar().theta_rad - before.target_polar().theta_rad));
          }
        }
        g_previous = g_now;
        maybe_sample(explorer, d);
        if (s.fixed_point && !candidates.empty()) break;
      }
    }
    if (candidates.empty()) {
      // The flight as explored is the flight: it ran into the keep-out sphere or the mission's end,
      // or no point of the revolution has an osculating trajectory.
      if (!inside_keep_out && explorer.time() < s.duration_s) result.end = MaintenanceEnd::kNoCandidate;
      flight = explorer;
      break;
    }
    inside_keep_out = false;  // whatever the exploration met after the chosen point never happens
    // 3. The closest to the nominal's sizes (one candidate when the point is fixed).
    const auto distance = [&](const Candidate& c) {
      return std::abs(c.sizes.rho_max_m - result.nominal.rho_max_m) + std::abs(c.sizes.rho_min_m - result.nominal.rho_min_m);
    };
    const Candidate& chosen = *std::min_element(candidates.begin(), candidates.end(),
                                                [&](const Candidate& a, const Candidate& b) { return distance(a) < distance(b); });
    if (result.total_delta_v_m_s + chosen.delta_v.norm() > s.budget_m_s) {
      result.end = MaintenanceEnd::kBudget;
      break;
    }
    // 4. Back to the chosen point, the impulse, the new reference.
    if (!flush(chosen.flight.time())) {
      result.stopped = true;
      break;
    }
    flight = chosen.flight;
    theta = chosen.theta_unwrapped;
    const Vector3d flown = chosen.delta_v + (s.execution_error ? s.execution_error() : Vector3d::Zero());
    flight.apply_impulse(flown);
    next_sample = sample_interval_s > 0 ? sample_interval_s * std::ceil(flight.time() / sample_interval_s - 1e-9) : 0;
    const RelativeState after = flight.relative();
    Correction c;
    c.t_s = flight.time();
    c.point = chosen.point;
    c.theta_rad = chosen.theta;
    c.position_m = chosen.flight.relative().rho_m;
    c.delta_v_m_s = flown;
    c.alpha_rad = flown.norm() > 0 ? std::acos(std::min(1.0, std::abs(flown.x()) / flown.norm())) : 0;
    c.sizes_after = chosen.sizes;
    result.corrections.push_back(c);
    result.total_delta_v_m_s += flown.norm();
    tracker = DeformationTracker(measure, after, rate_now(flight), chosen.sizes.rho_max_m);
    t_reference = flight.time();
  }
  if (inside_keep_out) result.end = MaintenanceEnd::kKeepOut;
  if (!result.stopped && !flush(flight.time())) result.stopped = true;
  result.duration_s = flight.time();
  return result;
}

}  // namespace orbitlab::relative
