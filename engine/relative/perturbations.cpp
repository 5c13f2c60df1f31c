#include "engine/relative/perturbations.h"

#include <cmath>
#include <stdexcept>

#include "engine/core/constants.h"
#include "engine/integrate/rk4.h"
#include "engine/relative/passive_flight.h"

namespace orbitlab::relative {

using Eigen::Vector3d;

double differential_drag_m_s2(double density, double ballistic_difference, double r, double mu) {
  return density * (mu / r) * ballistic_difference;  // S1 (1.3), (4.1): P_y = rho_a V^2 Δσ, V^2 = mu/r
}

MeanDifferentialAccelerations mean_differential_accelerations(const orbit::ForceModel& j2_field,
                                                              const orbit::ForceModel& moon_field,
                                                              const TargetOrbit& target, const RelativeState& relative,
                                                              double step_s) {
  if (!(step_s > 0)) throw std::invalid_argument("mean_differential_accelerations: step must be positive");
  const double mu = j2_field.mu();
  const double a = (target.earth_radius_m + target.perigee_altitude_m) / (1 - target.eccentricity);
  const double period = 2 * constants::kPi * std::sqrt(a * a * a / mu);
  const auto point_mass = [mu](const Vector3d& r) -> Vector3d { return -mu * r / std::pow(r.norm(), 3); };
  const auto j2_part = [&](double t, const Vector3d& r, const Vector3d& v) -> Vector3d {
    return j2_field.acceleration(t, r, v) - point_mass(r);
  };
  const auto moon_part = [&](double t, const Vector3d& r, const Vector3d& v) -> Vector3d {
    return moon_field.acceleration(t, r, v) - point_mass(r);
  };

  CentralFieldState s = central_field_state(target_polar(target, mu), relative);
  const auto f = [mu](double, const CentralFieldState& y) { return central_field_derivative(y, mu); };
  MeanDifferentialAccelerations sum;
  // Trapezoidal mean over the revolution: the target where (1.1) carries it, the inspector from
  // the relative state.
  const auto add = [&](double t, const CentralFieldState& y, double weight) {
    TargetOrbit at = target;
    at.arg_latitude_rad = y[8];
    const frames::State tgt = target_eci(at, mu);
    const frames::State ins = inspector_eci(tgt, {y.head<3>(), y.segment<3>(3)});
    sum.j2_m_s2 += weight * (j2_part(t, ins.r, ins.v) - j2_part(t, tgt.r, tgt.v)).norm();
    sum.moon_m_s2 += weight * (moon_part(t, ins.r, ins.v) - moon_part(t, tgt.r, tgt.v)).norm();
  };
  double t = 0;
  for (;;) {
    const double h = std::min(step_s, period - t);
    add(t, s, 0.5 * h);
    s = integrate::rk4_step(f, t, s, h);
    t += h;
    add(t, s, 0.5 * h);
    if (t >= period) break;
  }
  return {sum.j2_m_s2 / period, sum.moon_m_s2 / period};
}

PlanarDragFlightResult run_planar_drag_flight(double r, double mu, const Eigen::Vector4d& start, double drag,
                                              double threshold, double step_s, double duration_s) {
  if (!(step_s > 0) || !(duration_s > 0) || !(r > 0)) {
    throw std::invalid_argument("planar drag flight needs a positive radius, step and duration");
  }
  const double n = std::sqrt(mu / (r * r * r));
  const TargetPolar target{r, 0, 0, n};
  const auto relative_of = [](const Eigen::Vector4d& s) {
    return RelativeState{Vector3d(s[0], s[1], 0), Vector3d(s[2], s[3], 0)};
  };
  PlanarDragFlightResult result;
  result.rho_max_m = nominal_sizes(target, relative_of(start), mu, 2 * constants::kPi / n, std::min(step_s, 10.0)).rho_max_m;
  const Eigen::Vector2d centre0 = ellipse_centre(relative_of(start), n);
  const auto f = [&](double, const Eigen::Vector4d& s) {
    return planar_drag_derivative(s, r, n, drag, Eigen::Vector2d::Zero());
  };
  Eigen::Vector4d s = start;
  double t = 0, deformation = 0;
  while (t < duration_s && !result.t_star_s) {
    const double h = std::min(step_s, duration_s - t);
    s = integrate::rk4_step(f, t, s, h);
    const double previous = deformation;
    deformation = (ellipse_centre(relative_of(s), n) - centre0).norm() / result.rho_max_m;
    if (deformation > threshold) {
      result.t_star_s = t + (threshold - previous) / (deformation - previous) * h;
    }
    t += h;
    result.max_deformation = std::max(result.max_deformation, deformation);
  }
  result.duration_s = t;
  return result;
}

}  // namespace orbitlab::relative
