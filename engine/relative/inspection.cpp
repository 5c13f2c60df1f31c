#include "engine/relative/inspection.h"

#include <cmath>
#include <stdexcept>

#include <Eigen/Geometry>

#include "engine/core/constants.h"
#include "engine/core/kepler.h"

namespace orbitlab::relative {

using Eigen::Matrix3d;
using Eigen::Vector3d;

namespace {

double semi_major_axis(const TargetOrbit& o) {
  return (o.earth_radius_m + o.perigee_altitude_m) / (1 - o.eccentricity);
}

}  // namespace

TargetPolar target_polar(const TargetOrbit& o, double mu) {
  const double a = semi_major_axis(o);
  const double p = a * (1 - o.eccentricity * o.eccentricity);
  const double nu = o.arg_latitude_rad - o.arg_perigee_rad;
  TargetPolar t;
  t.theta_rad = o.arg_latitude_rad;
  t.r_m = p / (1 + o.eccentricity * std::cos(nu));
  t.theta_dot_rad_s = std::sqrt(mu * p) / (t.r_m * t.r_m);
  // S1 (2.1): r' = theta' r e sin(theta - omega) / (1 + e cos(theta - omega)).
  t.r_dot_m_s = t.theta_dot_rad_s * t.r_m * o.eccentricity * std::sin(nu) / (1 + o.eccentricity * std::cos(nu));
  return t;
}

frames::State target_eci(const TargetOrbit& o, double mu) {
  kepler::Elements el;
  el.semi_major_axis_m = semi_major_axis(o);
  el.eccentricity = o.eccentricity;
  el.inclination_rad = o.inclination_rad;
  el.raan_rad = o.raan_rad;
  el.arg_perigee_rad = o.arg_perigee_rad;
  el.arg_latitude_rad = o.arg_latitude_rad;
  const auto s = kepler::state_from_elements(el, mu);
  return {s.r_m, s.v_m_s};
}

// OSK is frames::s1_orbital_frame: rho = M dr, rho' = M dv - w x rho (w about z).
Matrix3d eci_to_osk(const frames::State& target) { return frames::s1_orbital_frame(target).rotation; }

RelativeState relative_in_osk(const frames::State& target, const frames::State& inspector) {
  const frames::State s = frames::s1_orbital_frame(target).from_parent(inspector);
  return {s.r, s.v};
}

frames::State inspector_eci(const frames::State& target, const RelativeState& rel) {
  return frames::s1_orbital_frame(target).to_parent({rel.rho_m, rel.rho_dot_m_s});
}

double target_energy(const TargetPolar& t, double mu) {
  return 0.5 * (t.r_dot_m_s * t.r_dot_m_s + std::pow(t.theta_dot_rad_s * t.r_m, 2)) - mu / t.r_m;
}

double inspector_energy(const TargetPolar& t, const RelativeState& rel, double mu) {
  const Vector3d& p = rel.rho_m;
  const Vector3d& v = rel.rho_dot_m_s;
  // Inertial velocity components along the OSK axes (2.2).
  const double vx = t.r_dot_m_s + v.x() - t.theta_dot_rad_s * p.y();
  const double vy = v.y() + t.theta_dot_rad_s * (t.r_m + p.x());
  return 0.5 * (vx * vx + vy * vy + v.z() * v.z()) - mu / Vector3d(t.r_m + p.x(), p.y(), p.z()).norm();
}

Vector3d hill_velocity(const TargetPolar& t, const Vector3d& rho) {
  return {rho.y() * t.theta_dot_rad_s / 2, -2 * rho.x() * t.theta_dot_rad_s, 0};
}

Vector3d energy_matched_velocity(const TargetPolar& t, const Vector3d& rho, double z_dot, double mu,
                                 double perturbing_potential_difference) {
  const double w = t.theta_dot_rad_s, r = t.r_m;
  const double x_dot = rho.y() * w / 2;
  const double radial = x_dot - w * rho.y();  // (x' - theta' y)
  const double distance = Vector3d(r + rho.x(), rho.y(), rho.z()).norm();
  // (2.8): the energy balance solved for y'.
  const double discriminant = w * w * r * r - radial * (radial + 2 * t.r_dot_m_s) -
                              2 * (mu / r - mu / distance) + 2 * perturbing_potential_difference - z_dot * z_dot;
  if (discriminant < 0) {
    throw std::domain_error("no energy-matched relative velocity from this position (the inspector "
                            "would need more energy than a tangential velocity can give)");
  }
  return {x_dot, -w * (r + rho.x()) + std::sqrt(discriminant), z_dot};
}

std::vector<double> critical_arguments_of_latitude(double inclination_rad) {
  const double s = 1 / (std::sqrt(3.0) * std::abs(std::sin(inclination_rad)));
  if (!(s <= 1)) return {};
  const double base = std::asin(s);  // (2.12): arcsin(+-1 / (sqrt 3 sin i)) and pi minus those
  return {base, constants::kPi - base, constants::kPi + base, 2 * constants::kPi - base};
}

CentralFieldState central_field_state(const TargetPolar& t, const RelativeState& rel) {
  CentralFieldState s;
  s << rel.rho_m, rel.rho_dot_m_s, t.r_m, t.r_dot_m_s, t.theta_rad, t.theta_dot_rad_s;
  return s;
}

CentralFieldState central_field_derivative(const CentralFieldState& s, double mu) {
  const double x = s[0], y = s[1], z = s[2], xd = s[3], yd = s[4];
  const double r = s[6], rd = s[7], wd = s[9];
  const double wdd = -2 * rd * wd / r;  // theta''
  const double d3 = three_halves_power((r + x) * (r + x) + y * y + z * z);
  CentralFieldState ds;
  ds.head<3>() = s.segment<3>(3);
  ds[3] = 2 * wd * yd + wdd * y + wd * wd * x + mu / (r * r) - mu * (r + x) / d3;  // (1.1)
  ds[4] = wd * wd * y - 2 * wd * xd - wdd * x - mu * y / d3;
  ds[5] = -mu * z / d3;
  ds[6] = rd;
  ds[7] = r * wd * wd - mu / (r * r);
  ds[8] = wd;
  ds[9] = wdd;
  return ds;
}

HcwState hcw_derivative(const HcwState& s, double n) {
  HcwState ds;
  ds.head<3>() = s.tail<3>();
  ds[3] = 3 * n * n * s[0] + 2 * n * s[4];
  ds[4] = -2 * n * s[3];
  ds[5] = -n * n * s[2];
  return ds;
}

Eigen::Vector4d planar_drag_derivative(const Eigen::Vector4d& s, double r, double w, double drag,
                                       const Eigen::Vector2d& u) {
  const double x = s[0], y = s[1], xd = s[2], yd = s[3];
  const double k = w * w * r * r * r / three_halves_power((r + x) * (r + x) + y * y);  // mu / d^3, mu = theta'^2 r^3
  Eigen::Vector4d ds;
  ds[0] = xd;
  ds[1] = yd;
  ds[2] = 2 * w * yd + w * w * (r + x) - k * (r + x) + u[0];  // (1.3)
  ds[3] = -2 * w * xd + w * w * y - k * y + drag + u[1];
  return ds;
}

}  // namespace orbitlab::relative
