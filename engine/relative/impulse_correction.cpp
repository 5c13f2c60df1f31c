#include "engine/relative/impulse_correction.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>

#include "engine/core/constants.h"
#include "engine/core/kepler.h"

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

// The impulse a point would get — onto the osculating trajectory (2.8), or the fixed one — and
// the sizes after it; nullopt where no energy-matched velocity passes through the point.
struct Proposal {
  Vector3d delta_v;
  NominalSizes sizes;
};
std::optional<Proposal> propose(const orbit::ForceModel& forces, const CorrectionSettings& s, double t, const TargetPolar& p,
                                const RelativeState& b, const Vector3d& r_inspector, const Vector3d& r_target) {
  const double mu = forces.mu();
  RelativeState after = b;
  try {
    TargetPolar reference = p;
    if (s.nominal_target_radius_m) {
      reference.r_m = *s.nominal_target_radius_m;
      reference.r_dot_m_s = 0;
      reference.theta_dot_rad_s = std::sqrt(mu / std::pow(reference.r_m, 3));
    }
    if (s.fixed_magnitude_m_s) {
      after.rho_dot_m_s.x() += *s.fixed_magnitude_m_s;  // along the local vertical (zenith)
    } else if (s.hill_drift_free) {
      after.rho_dot_m_s = hill_velocity(reference, b.rho_m);  // (1.1)'s closed HCW ellipse
      after.rho_dot_m_s.z() = b.rho_dot_m_s.z();
    } else {
      double perturbing = 0;
      if (s.match_field_energy) {
        // U - mu/r at each spacecraft: energy_integral(t, r, 0) = -U.
        perturbing = (-forces.energy_integral(t, r_inspector, Vector3d::Zero()) - mu / r_inspector.norm()) -
                     (-forces.energy_integral(t, r_target, Vector3d::Zero()) - mu / r_target.norm());
      }
      after.rho_dot_m_s = energy_matched_velocity(reference, b.rho_m, b.rho_dot_m_s.z(), mu, perturbing);  // (2.8)
    }
  } catch (const std::domain_error&) {
    return std::nullopt;
  }
  return Proposal{after.rho_dot_m_s - b.rho_dot_m_s, sizes_from(p, after, mu, s.flight.step_s)};
}

// The four θ0* after the unwrapped argument of latitude `theta`, in the order they come, with k.
std::vector<std::pair<double, int>> critical_crossings(const std::vector<double>& critical, double theta) {
  std::vector<std::pair<double, int>> crossings;
  for (int k = 0; k < 4; ++k) {
    double at = critical[k] + kTwoPi * std::floor(theta / kTwoPi);
    while (at <= theta + 1e-9) at += kTwoPi;
    crossings.push_back({at, k + 1});
  }
  std::sort(crossings.begin(), crossings.end());
  return crossings;
}

// The geometric events of points A-D: zero crossings of this function of the relative position.
struct PointEvents {
  CorrectionPoints points;
  Eigen::Vector2d nominal_centre;
  NominalSizes nominal;
  double operator()(const Vector3d& r) const {
    if (points == CorrectionPoints::kLocalVertical) return r.y();
    const double u = (r.x() - nominal_centre.x()) / nominal.rho_min_m;
    const double v = (r.y() - nominal_centre.y()) / nominal.rho_max_m;
    return u * u + v * v - 1;  // < 0 inside the nominal
  }
  int point(const Vector3d& at, double g_before) const {
    return points == CorrectionPoints::kLocalVertical ? (at.x() >= 0 ? 1 : 2) : (g_before > 0 ? 1 : 2);
  }
};

// The closest to the nominal's sizes (sum of the two absolute differences).
template <class C>
const C& closest(const std::vector<C>& candidates, const NominalSizes& nominal) {
  const auto distance = [&](const C& c) {
    return std::abs(c.sizes.rho_max_m - nominal.rho_max_m) + std::abs(c.sizes.rho_min_m - nominal.rho_min_m);
  };
  return *std::min_element(candidates.begin(), candidates.end(),
                           [&](const C& a, const C& b) { return distance(a) < distance(b); });
}

Correction correction_of(double t, int point, double theta, const Vector3d& position, const Vector3d& flown,
                         const NominalSizes& sizes) {
  Correction c;
  c.t_s = t;
  c.point = point;
  c.theta_rad = theta;
  c.position_m = position;
  c.delta_v_m_s = flown;
  c.alpha_rad = flown.norm() > 0 ? std::acos(std::min(1.0, std::abs(flown.x()) / flown.norm())) : 0;
  c.sizes_after = sizes;
  return c;
}

// Samples are held back while the candidates of a revolution are explored: only those up to the
// chosen impulse belong to the flight.
class HeldSamples {
 public:
  HeldSamples(double interval_s, const std::function<bool(const PassiveSample&)>& on_sample)
      : interval_(interval_s), on_sample_(on_sample) {}
  bool due(double t) const { return interval_ > 0 && t + 1e-9 >= next_; }
  void hold(const PassiveSample& p) {
    held_.push_back(p);
    next_ += interval_;
  }
  // Hands on those up to `up_to` and forgets the rest; false when the callback asks to stop.
  bool release(double up_to) {
    for (const PassiveSample& p : held_) {
      if (p.t_s > up_to + 1e-9) break;
      if (on_sample_ && !on_sample_(p)) return false;
    }
    held_.clear();
    return true;
  }
  void next_at(double t) { next_ = t; }
  double next() const { return next_; }
  double interval() const { return interval_; }

 private:
  double interval_;
  const std::function<bool(const PassiveSample&)>& on_sample_;
  double next_ = 0;
  std::vector<PassiveSample> held_;
};

// A dense-output flight (RKF7(8) or Adams) walked instant by instant: the ends of its steps,
// equal parts of a step longer than the check interval, and the limits asked for. The target's
// argument of latitude is followed (unwrapped) only where a move names one to stop at: a passive
// stretch needs none, and its trigonometry would cost as much as the steps. An impulse restarts
// the integrator.
template <class Flight>
class FlightWalk {
 public:
  FlightWalk(Flight flight, double end_s) : flight_(std::move(flight)), end_(end_s), now_(flight_.now()) {}
  const FlightInstant& now() const { return now_; }
  double time() const { return now_.t_s; }
  // Unwrapped along the moves that followed it; a new count (in [0, 2 pi)) after those that did not.
  double theta() {
    if (!theta_known_) {
      theta_ = arg_latitude(now_);
      theta_known_ = true;
    }
    return theta_;
  }
  // Any instant from the last one before now() to now() (they lie in one step).
  FlightInstant at(double t) const { return flight_.at(t); }
  FlightState state_at(double t) const { return flight_.state_at(t); }
  // The unwrapped argument of latitude at an instant near now().
  double theta_at(const FlightInstant& i) { return theta() + wrap_pi(arg_latitude(i) - arg_latitude(now_)); }

  // On to the next instant, not beyond limit_s (when it lies ahead) nor past the unwrapped
  // argument of latitude stop_theta (infinite: not followed): the instant then lands on it, by
  // secant on the interpolant (theta is nearly linear over a step).
  void move(double limit_s, double check_s, double stop_theta) {
    const bool follow = std::isfinite(stop_theta);
    const double theta_now = follow ? theta() : 0, u_now = follow ? arg_latitude(now_) : 0;
    if (now_.t_s >= flight_.time()) flight_.advance(end_);
    const double start = flight_.step_start(), length = flight_.time() - start;
    const int parts = std::max(1, static_cast<int>(std::ceil(length / check_s - 1e-9)));
    const int next_part = static_cast<int>(std::floor((now_.t_s - start) / (length / parts) + 1e-9)) + 1;
    double t = next_part >= parts ? flight_.time() : start + next_part * (length / parts);
    if (limit_s > now_.t_s) t = std::min(t, limit_s);
    t = std::min(t, end_);
    FlightInstant next = flight_.at(t);
    if (!follow) {
      now_ = next;
      theta_known_ = false;
      return;
    }
    const auto theta_of = [&](const FlightInstant& i) { return theta_now + wrap_pi(arg_latitude(i) - u_now); };
    double theta = theta_of(next);
    if (theta > stop_theta) {
      double lo = now_.t_s, theta_lo = theta_now, hi = t, theta_hi = theta;
      for (int k = 0; k < 8 && std::abs(theta - stop_theta) > 1e-11; ++k) {
        t = std::clamp(lo + (stop_theta - theta_lo) / (theta_hi - theta_lo) * (hi - lo), lo, hi);
        next = flight_.at(t);
        theta = theta_of(next);
        if (theta > stop_theta) {
          hi = t;
          theta_hi = theta;
        } else {
          lo = t;
          theta_lo = theta;
        }
      }
      theta = stop_theta;  // landed on it (to within the secant's last correction)
    }
    now_ = next;
    theta_ = theta;
  }
  // Back to an instant between the last one and now() (where a threshold was crossed).
  void back_to(double t) {
    now_ = flight_.at(t);
    theta_known_ = false;
  }
  void restart(double t, const FlightState& state, double theta_unwrapped) {
    flight_.restart(t, state);
    now_ = flight_.now();
    theta_ = theta_unwrapped;
    theta_known_ = true;
  }

 private:
  static double arg_latitude(const FlightInstant& i) { return kepler::arg_latitude_from_state(i.target.r, i.target.v); }

  Flight flight_;
  double end_;
  FlightInstant now_;
  double theta_ = 0;
  bool theta_known_ = false;
};

struct DenseCandidate {
  FlightState state;  // at the crossing, before the impulse
  double t;
  int point;
  double theta;
  double theta_unwrapped;
  Vector3d position;  // in OSK
  Vector3d delta_v;
  NominalSizes sizes;
};

// run_impulse_maintenance on a dense-output flight: the same algorithm as the RK4 path below,
// with (1.5), (1.6) and the keep-out sphere checked at every instant of the walk (at least every
// monitor_interval_s), t* of the centre drift by bisection on the interpolant, the crossings of
// θ0* and of points A-D located on it, and the flight restarted at the chosen point.
template <class Flight>
MaintenanceResult dense_impulse_maintenance(Flight flight, const orbit::ForceModel& forces, const RelativeState& relative,
                                            const CorrectionSettings& s, const std::vector<double>& critical,
                                            DeformationMeasure measure, double sample_interval_s,
                                            const std::function<bool(const PassiveSample&)>& on_sample) {
  const double mu = forces.mu();
  const double check = s.flight.monitor_interval_s;
  if (!(check > 0)) throw std::invalid_argument("impulse maintenance needs a positive monitor interval");
  // Points A-D are looked for at RK4's resolution at least (10 s): a short dip into the nominal
  // would slip between coarser instants; one revolution per correction costs little.
  const double event_check = std::min(check, 10.0);
  constexpr double kNever = std::numeric_limits<double>::infinity();

  MaintenanceResult result;
  FlightWalk<Flight> walk(std::move(flight), s.duration_s);
  result.nominal = sizes_from(target_polar_of(walk.now().target, mu), relative, mu, s.flight.step_s);
  const PointEvents events{s.points, ellipse_centre(relative, walk.now().rate_rad_s), result.nominal};
  DeformationTracker tracker(measure, relative, walk.now().rate_rad_s, result.nominal.rho_max_m);
  double t_reference = 0;
  double flight_end = 0;  // where the flight is (the walk may be exploring the revolution after it)
  HeldSamples samples(sample_interval_s, on_sample);
  const auto maybe_sample = [&](const FlightInstant& i, double deformation) {
    if (samples.due(i.t_s)) samples.hold({i.t_s, i.relative, i.relative.rho_m.norm(), deformation});
  };
  maybe_sample(walk.now(), 0);

  bool inside_keep_out = false;
  // One instant on, with the deformation and the keep-out check.
  const auto advance = [&](DeformationTracker& d, double limit_s, double check_s, double stop_theta) {
    const Vector3d r_before = walk.now().target.r;
    walk.move(samples.interval() > 0 ? std::min(limit_s, samples.next()) : limit_s, check_s, stop_theta);
    const FlightInstant& now = walk.now();
    if (s.keep_out_m > 0 && now.relative.rho_m.norm() < s.keep_out_m) inside_keep_out = true;
    return d.update(now.relative, now.rate_rad_s, r_before, now.target.r);
  };

  while (true) {
    // 1. Passive flight until (1.5) breaks (or the stretch's cap).
    double deformation = tracker.value();
    const double stretch_end = s.max_passive_s ? std::min(s.duration_s, t_reference + *s.max_passive_s) : s.duration_s;
    const auto outside_region = [&] {
      if (!s.region_trigger) return false;
      const double d = walk.now().relative.rho_m.norm();
      return d < s.flight.region_min_factor * result.nominal.rho_min_m || d > s.flight.region_max_factor * result.nominal.rho_max_m;
    };
    while (walk.time() < stretch_end && deformation <= s.flight.threshold && !inside_keep_out && !outside_region()) {
      const double before = walk.time();
      deformation = advance(tracker, stretch_end, check, kNever);
      if (deformation > s.flight.threshold && measure == DeformationMeasure::kCentreDrift) {
        double lo = before, hi = walk.time();
        for (int k = 0; k < 48 && hi - lo > 1e-6; ++k) {
          const double mid = 0.5 * (lo + hi);
          const FlightInstant probe = walk.at(mid);
          (tracker.centre_drift(probe.relative, probe.rate_rad_s) > s.flight.threshold ? hi : lo) = mid;
        }
        walk.back_to(hi);
      }
      maybe_sample(walk.now(), deformation);
    }
    flight_end = walk.time();
    const double t_star = flight_end - t_reference;
    if (result.corrections.empty()) {
      result.initial_t_star_s = t_star;
    } else {
      result.corrections.back().t_star_s = t_star;
      result.total_t_star_s += t_star;
    }
    if (inside_keep_out || flight_end >= s.duration_s) break;
    if (static_cast<int>(result.corrections.size()) >= s.max_impulses) {
      result.end = MaintenanceEnd::kImpulses;
      break;
    }

    // 2. The candidates of the next revolution, in the order they come.
    std::vector<DenseCandidate> candidates;
    DeformationTracker explorer_tracker = tracker;
    const auto consider = [&](const FlightInstant& at, int point, double theta_unwrapped) {
      const FlightState y = walk.state_at(at.t_s);
      const TargetPolar p = target_polar_of(at.target, mu);
      const std::optional<Proposal> q = propose(forces, s, at.t_s, p, at.relative, y.segment<3>(6), y.segment<3>(0));
      if (q) candidates.push_back({y, at.t_s, point, p.theta_rad, theta_unwrapped, at.relative.rho_m, q->delta_v, q->sizes});
    };
    if (s.points == CorrectionPoints::kCriticalArguments) {
      for (const auto& [at, point] : critical_crossings(critical, walk.theta())) {
        while (walk.theta() < at - 1e-10 && walk.time() < s.duration_s && !inside_keep_out) {
          const double d = advance(explorer_tracker, s.duration_s, check, at);
          maybe_sample(walk.now(), d);
        }
        if (walk.time() >= s.duration_s || inside_keep_out) break;
        if (s.fixed_point && *s.fixed_point != point) continue;
        consider(walk.now(), point, at);
        if (s.fixed_point && !candidates.empty()) break;
      }
    } else {
      // A, B or C, D: the zero crossings over one revolution, each located to 1 ms by bisection
      // on the interpolant.
      const double end_theta = walk.theta() + kTwoPi;
      double g_previous = events(walk.now().relative.rho_m);
      while (walk.theta() < end_theta && walk.time() < s.duration_s && !inside_keep_out) {
        const double before = walk.time();
        const double d = advance(explorer_tracker, s.duration_s, event_check, end_theta);
        const double g_now = events(walk.now().relative.rho_m);
        if ((g_previous < 0) != (g_now < 0)) {
          double lo = before, hi = walk.time();
          FlightInstant at = walk.now();
          while (hi - lo > 1e-3) {
            const FlightInstant probe = walk.at(0.5 * (lo + hi));
            if ((events(probe.relative.rho_m) < 0) != (g_previous < 0)) {
              hi = probe.t_s;
              at = probe;
            } else {
              lo = probe.t_s;
            }
          }
          const int point = events.point(at.relative.rho_m, g_previous);
          if (!s.fixed_point || *s.fixed_point == point) consider(at, point, walk.theta_at(at));
        }
        g_previous = g_now;
        maybe_sample(walk.now(), d);
        if (s.fixed_point && !candidates.empty()) break;
      }
    }
    if (candidates.empty()) {
      if (!inside_keep_out && walk.time() < s.duration_s) result.end = MaintenanceEnd::kNoCandidate;
      flight_end = walk.time();
      break;
    }
    inside_keep_out = false;  // whatever the exploration met after the chosen point never happens
    // 3. The closest to the nominal's sizes (one candidate when the point is fixed).
    const DenseCandidate& chosen = closest(candidates, result.nominal);
    if (result.total_delta_v_m_s + chosen.delta_v.norm() > s.budget_m_s) {
      result.end = MaintenanceEnd::kBudget;
      break;
    }
    // 4. Back to the chosen point, the impulse, the new reference.
    if (!samples.release(chosen.t)) {
      result.stopped = true;
      break;
    }
    const Vector3d flown = chosen.delta_v + (s.execution_error ? s.execution_error() : Vector3d::Zero());
    FlightState y = chosen.state;
    apply_impulse(y, flown);
    walk.restart(chosen.t, y, chosen.theta_unwrapped);
    flight_end = chosen.t;
    if (sample_interval_s > 0) samples.next_at(sample_interval_s * (std::floor(chosen.t / sample_interval_s + 1e-9) + 1));
    result.corrections.push_back(correction_of(chosen.t, chosen.point, chosen.theta, chosen.position, flown, chosen.sizes));
    result.total_delta_v_m_s += flown.norm();
    tracker = DeformationTracker(measure, walk.now().relative, walk.now().rate_rad_s, chosen.sizes.rho_max_m);
    t_reference = chosen.t;
  }
  if (inside_keep_out) result.end = MaintenanceEnd::kKeepOut;
  if (!result.stopped && !samples.release(flight_end)) result.stopped = true;
  result.duration_s = flight_end;
  return result;
}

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
  const auto dense = [&](auto flight) {
    return dense_impulse_maintenance(std::move(flight), forces, relative, s, critical, measure, sample_interval_s, on_sample);
  };
  const bool moon = forces.two_body_moon() != nullptr;  // 18 coordinates with it, 12 without
  if (s.flight.integrator == FlightIntegrator::kRkf78) {
    if (!(s.flight.rel_tolerance > 0)) throw std::invalid_argument("impulse maintenance needs a positive tolerance");
    const double tol = s.flight.rel_tolerance, max_step = target_period_s(target, mu) / kMaxFlightStepsPerRevolution;
    if (moon) return dense(AdaptiveTwoSpacecraftFlight<18>(forces, target, relative, tol, h, max_step));
    return dense(AdaptiveTwoSpacecraftFlight<12>(forces, target, relative, tol, h, max_step));
  }
  if (s.flight.integrator == FlightIntegrator::kAdams8) {
    if (moon) return dense(MultistepTwoSpacecraftFlight<18>(forces, target, relative, h));
    return dense(MultistepTwoSpacecraftFlight<12>(forces, target, relative, h));
  }

  MaintenanceResult result;
  TwoSpacecraftFlight flight(forces, target, relative);
  result.nominal = sizes_from(flight.target_polar(), relative, mu, h);
  const auto rate_now = [](const TwoSpacecraftFlight& f) { return frames::s1_orbital_frame(f.target()).omega.z(); };
  const Eigen::Vector2d nominal_centre = ellipse_centre(relative, rate_now(flight));
  const PointEvents events{s.points, nominal_centre, result.nominal};
  const auto event_function = [&](const TwoSpacecraftFlight& f) { return events(f.relative().rho_m); };
  DeformationTracker tracker(measure, relative, rate_now(flight), result.nominal.rho_max_m);
  double theta = flight.target_polar().theta_rad;  // unwrapped along the flight
  double t_reference = 0;                          // the last impulse (or the start)
  HeldSamples samples(sample_interval_s, on_sample);
  const auto maybe_sample = [&](const TwoSpacecraftFlight& f, double deformation) {
    if (!samples.due(f.time())) return;
    const RelativeState rel = f.relative();
    samples.hold({f.time(), rel, rel.rho_m.norm(), deformation});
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
      const std::optional<Proposal> q = propose(forces, s, at.time(), p, at.relative(), at.inspector().r, at.target().r);
      if (q) candidates.push_back({at, point, p.theta_rad, theta_unwrapped, q->delta_v, q->sizes});
    };
    if (s.points == CorrectionPoints::kCriticalArguments) {
      for (const auto& [at, point] : critical_crossings(critical, theta)) {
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
          const int point = events.point(at.relative().rho_m, g_previous);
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
    const Candidate& chosen = closest(candidates, result.nominal);
    if (result.total_delta_v_m_s + chosen.delta_v.norm() > s.budget_m_s) {
      result.end = MaintenanceEnd::kBudget;
      break;
    }
    // 4. Back to the chosen point, the impulse, the new reference.
    if (!samples.release(chosen.flight.time())) {
      result.stopped = true;
      break;
    }
    flight = chosen.flight;
    theta = chosen.theta_unwrapped;
    const Vector3d flown = chosen.delta_v + (s.execution_error ? s.execution_error() : Vector3d::Zero());
    flight.apply_impulse(flown);
    samples.next_at(sample_interval_s > 0 ? sample_interval_s * std::ceil(flight.time() / sample_interval_s - 1e-9) : 0);
    const RelativeState after = flight.relative();
    result.corrections.push_back(
        correction_of(flight.time(), chosen.point, chosen.theta, chosen.flight.relative().rho_m, flown, chosen.sizes));
    result.total_delta_v_m_s += flown.norm();
    tracker = DeformationTracker(measure, after, rate_now(flight), chosen.sizes.rho_max_m);
    t_reference = flight.time();
  }
  if (inside_keep_out) result.end = MaintenanceEnd::kKeepOut;
  if (!result.stopped && !samples.release(flight.time())) result.stopped = true;
  result.duration_s = flight.time();
  return result;
}

}  // namespace orbitlab::relative
