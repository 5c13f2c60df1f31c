#pragma once
// Two-body (Keplerian) motion: osculating elements <-> Cartesian state in an inertial frame.
// In core because both the environment (the two-body Moon) and orbit/ use it.
// Angles in rad, lengths in m. The argument of latitude u = omega + nu is carried
// explicitly so that near-circular orbits (where omega and nu are ill-defined) keep a
// well-defined position angle.

#include <Eigen/Core>

namespace orbitlab::kepler {

struct Elements {
  double semi_major_axis_m = 0;
  double eccentricity = 0;
  double inclination_rad = 0;
  double raan_rad = 0;
  double arg_perigee_rad = 0;
  double true_anomaly_rad = 0;
  double arg_latitude_rad = 0;  // omega + nu, in [0, 2 pi)
};

struct CartesianState {
  Eigen::Vector3d r_m;
  Eigen::Vector3d v_m_s;
};

// State from elements; uses raan, inclination, arg_latitude (u) and arg_perigee (omega);
// the true anomaly is taken as u - omega. Requires 0 <= e < 1 and a > 0.
CartesianState state_from_elements(const Elements& elements, double mu_m3_s2);

// Elements from a bound state (specific energy < 0). For e below ~1e-10 the argument of
// perigee is set to 0 and nu = u; for equatorial orbits the node is set to the x axis.
Elements elements_from_state(const CartesianState& state, double mu_m3_s2);
// Its argument of latitude alone (the same number), without the other elements' trigonometry.
double arg_latitude_from_state(const Eigen::Vector3d& r_m, const Eigen::Vector3d& v_m_s);

// Anomaly conversions for 0 <= e < 1. true_from_mean solves Kepler's equation M = E - e sin E by
// Newton iteration to machine precision.
double mean_from_true_anomaly(double true_anomaly_rad, double e);
double true_from_mean_anomaly(double mean_anomaly_rad, double e);

// Two-body (Keplerian) propagation of a bound state by dt seconds.
CartesianState propagate_kepler(const CartesianState& state, double mu_m3_s2, double dt_s);

// Wraps an angle into [0, 2 pi).
double wrap_two_pi(double angle_rad);

}  // namespace orbitlab::kepler
