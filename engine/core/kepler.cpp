#include "engine/core/kepler.h"

#include <cmath>
#include <utility>

#include <Eigen/Geometry>

#include "engine/core/constants.h"

namespace orbitlab::kepler {

using Eigen::Vector3d;
using constants::kPi;

double wrap_two_pi(double angle_rad) {
  double wrapped = std::fmod(angle_rad, 2.0 * kPi);
  if (wrapped < 0) wrapped += 2.0 * kPi;
  return wrapped;
}

CartesianState state_from_elements(const Elements& el, double mu) {
  const double a = el.semi_major_axis_m;
  const double e = el.eccentricity;
  const double nu = el.arg_latitude_rad - el.arg_perigee_rad;
  const double p = a * (1.0 - e * e);
  const double r = p / (1.0 + e * std::cos(nu));
  const double u = el.arg_latitude_rad;

  // Unit vectors of the orbital frame: radial and transverse, in the inertial frame.
  const double cO = std::cos(el.raan_rad), sO = std::sin(el.raan_rad);
  const double ci = std::cos(el.inclination_rad), si = std::sin(el.inclination_rad);
  const double cu = std::cos(u), su = std::sin(u);
  const Vector3d radial(cO * cu - sO * su * ci, sO * cu + cO * su * ci, su * si);
  const Vector3d transverse(-cO * su - sO * cu * ci, -sO * su + cO * cu * ci, cu * si);

  const double sqrt_mu_p = std::sqrt(mu / p);
  CartesianState s;
  s.r_m = r * radial;
  s.v_m_s = sqrt_mu_p * (e * std::sin(nu) * radial + (1.0 + e * std::cos(nu)) * transverse);
  return s;
}

namespace {
// The orbit plane's reference direction for u — the ascending node, or x for equatorial orbits —
// and that direction turned +90 degrees in the plane.
std::pair<Vector3d, Vector3d> plane_axes(const Vector3d& h, double hn) {
  const Vector3d node = Vector3d::UnitZ().cross(h);
  const double node_n = node.norm();
  const Vector3d node_dir = node_n > 1e-12 * hn ? Vector3d(node / node_n) : Vector3d::UnitX();
  return {node_dir, (h / hn).cross(node_dir)};
}
}  // namespace

double arg_latitude_from_state(const Vector3d& r, const Vector3d& v) {
  const Vector3d h = r.cross(v);
  const auto [node_dir, in_plane_normal] = plane_axes(h, h.norm());
  return wrap_two_pi(std::atan2(r.dot(in_plane_normal), r.dot(node_dir)));
}

Elements elements_from_state(const CartesianState& s, double mu) {
  const Vector3d& rv = s.r_m;
  const Vector3d& vv = s.v_m_s;
  const double r = rv.norm();
  const Vector3d h = rv.cross(vv);
  const double hn = h.norm();
  const Vector3d node = Vector3d::UnitZ().cross(h);
  const double node_n = node.norm();
  const Vector3d e_vec = vv.cross(h) / mu - rv / r;

  Elements el;
  const double energy = 0.5 * vv.squaredNorm() - mu / r;
  el.semi_major_axis_m = -mu / (2.0 * energy);
  el.eccentricity = e_vec.norm();
  el.inclination_rad = std::atan2(std::hypot(h.x(), h.y()), h.z());

  const auto [node_dir, in_plane_normal] = plane_axes(h, hn);
  el.raan_rad = node_n > 1e-12 * hn ? wrap_two_pi(std::atan2(node.y(), node.x())) : 0.0;

  el.arg_latitude_rad = wrap_two_pi(std::atan2(rv.dot(in_plane_normal), rv.dot(node_dir)));
  if (el.eccentricity > 1e-10) {
    el.arg_perigee_rad =
        wrap_two_pi(std::atan2(e_vec.dot(in_plane_normal), e_vec.dot(node_dir)));
  } else {
    el.arg_perigee_rad = 0.0;
  }
  el.true_anomaly_rad = wrap_two_pi(el.arg_latitude_rad - el.arg_perigee_rad);
  return el;
}

double mean_from_true_anomaly(double nu, double e) {
  const double E = 2 * std::atan2(std::sqrt(1 - e) * std::sin(nu / 2), std::sqrt(1 + e) * std::cos(nu / 2));
  return E - e * std::sin(E);
}

double true_from_mean_anomaly(double M, double e) {
  M = std::remainder(M, 2 * kPi);
  double E = e < 0.8 ? M : (M >= 0 ? kPi : -kPi);
  for (int k = 0; k < 50; ++k) {
    const double delta = (E - e * std::sin(E) - M) / (1 - e * std::cos(E));
    E -= delta;
    if (std::abs(delta) < 1e-15) break;
  }
  return 2 * std::atan2(std::sqrt(1 + e) * std::sin(E / 2), std::sqrt(1 - e) * std::cos(E / 2));
}

CartesianState propagate_kepler(const CartesianState& state, double mu, double dt) {
  Elements el = elements_from_state(state, mu);
  const double n = std::sqrt(mu / std::pow(el.semi_major_axis_m, 3));
  const double M = mean_from_true_anomaly(el.true_anomaly_rad, el.eccentricity) + n * dt;
  el.true_anomaly_rad = wrap_two_pi(true_from_mean_anomaly(M, el.eccentricity));
  el.arg_latitude_rad = wrap_two_pi(el.arg_perigee_rad + el.true_anomaly_rad);
  return state_from_elements(el, mu);
}

}  // namespace orbitlab::kepler
