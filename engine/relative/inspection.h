#pragma once
// S1 (Shcherbakov), chapters 1-2: an inspector's motion relative to a target in the target's
// orbital frame OSK — x along the target's radius vector, y in its orbit plane toward the motion,
// z = x × y (not S0's orbital axes). One state convention for every model: the relative position
// rho and velocity rho' (the derivative seen in OSK), in m and m/s.

#include <cmath>
#include <vector>

#include <Eigen/Core>

#include "engine/core/frames.h"

namespace orbitlab::relative {

// q^(3/2) of the inverse-cube terms |r|^-3 = (|r|^2)^(-3/2): q sqrt(q) is within an ulp of
// std::pow(q, 1.5) at a tenth of its cost (pow was 40 % of a chapter-4 campaign).
inline double three_halves_power(double q) { return q * std::sqrt(q); }

// S1's constants: with them Tables 2.1/2.2 reproduce to the printed digits.
inline constexpr double kS1EarthRadius_m = 6371.0e3;
inline constexpr double kS1EarthMu_m3_s2 = 398600.4418e9;

// The target's orbit at t = 0; theta_0 is its argument of latitude.
struct TargetOrbit {
  double perigee_altitude_m = 500e3;  // above a sphere of radius earth_radius_m
  double eccentricity = 0;
  double inclination_rad = 0;
  double raan_rad = 0;
  double arg_perigee_rad = 0;
  double arg_latitude_rad = 0;
  double earth_radius_m = kS1EarthRadius_m;
};

// The target in its orbit plane: radius, its rate, argument of latitude and its rate.
struct TargetPolar {
  double r_m = 0;
  double r_dot_m_s = 0;
  double theta_rad = 0;
  double theta_dot_rad_s = 0;
};
TargetPolar target_polar(const TargetOrbit& orbit, double mu);
frames::State target_eci(const TargetOrbit& orbit, double mu);

struct RelativeState {
  Eigen::Vector3d rho_m = Eigen::Vector3d::Zero();
  Eigen::Vector3d rho_dot_m_s = Eigen::Vector3d::Zero();
};

// --- Frames (S1 1.1, steps 3 and 6 of the two-spacecraft methodology) ---
// OSK is frames::s1_orbital_frame of the target; these name it in S1's terms.
// M: ECI -> OSK (rows: the x, y, z axes in ECI); for a Keplerian target S1's M0 (with its
// garbled (3,3) entry read as cos i).
Eigen::Matrix3d eci_to_osk(const frames::State& target);
// Relative state in OSK from both ECI states: rho = M dr, rho' = M (dv - w x dr), w = r x v / r^2.
RelativeState relative_in_osk(const frames::State& target, const frames::State& inspector);
// The inverse: r_c = r_t + M^T rho, v_c = v_t + M^T rho' + w x (M^T rho).
frames::State inspector_eci(const frames::State& target, const RelativeState& relative);

// --- Nominal design (S1 2.1-2.3) ---
// (2.1) and (2.2), the latter with the potential mu/|r + rho| (S1 prints the cube of the root).
double target_energy(const TargetPolar& target, double mu);
double inspector_energy(const TargetPolar& target, const RelativeState& relative, double mu);
// (2.9): the Hill ellipse, x0' = y0 theta'/2, y0' = -2 x0 theta', z0' = 0.
Eigen::Vector3d hill_velocity(const TargetPolar& target, const Eigen::Vector3d& rho);
// (2.8): x0' = y0 theta'/2 and the y0' that equalises the two energies (the "+" root, the other
// has no physical meaning), z0' free. Throws std::domain_error when no such y0' exists.
// `perturbing_potential_difference`: U_p(inspector) - U_p(target) of a perturbing potential
// (m^2/s^2, U > 0 convention) to be matched as well; 0 is S1's central field.
Eigen::Vector3d energy_matched_velocity(const TargetPolar& target, const Eigen::Vector3d& rho,
                                        double z_dot_m_s, double mu, double perturbing_potential_difference = 0);
// (2.12): the arguments of latitude where the J2 radial acceleration difference vanishes,
// sin^2(theta) sin^2(i) = 1/3, in [0, 2 pi) ascending; empty for i outside [35.26, 144.74] deg.
std::vector<double> critical_arguments_of_latitude(double inclination_rad);

// --- Models ---
// (1.1): nonlinear relative motion in a central field with the target's polar motion carried
// along: (x, y, z, x', y', z', r, r', theta, theta'). (S1 prints theta''^2 y in the x equation;
// the term is theta'' y.)
using CentralFieldState = Eigen::Matrix<double, 10, 1>;
CentralFieldState central_field_state(const TargetPolar& target, const RelativeState& relative);
CentralFieldState central_field_derivative(const CentralFieldState& s, double mu);

// (4.1): the Hill-Clohessy-Wiltshire linearisation about a circular orbit of rate n,
// (x, y, z, x', y', z').
using HcwState = Eigen::Matrix<double, 6, 1>;
HcwState hcw_derivative(const HcwState& s, double n_rad_s);

// (1.3): planar motion about a circular target (r, theta' constant; mu = theta'^2 r^3) with a
// along-track differential-drag acceleration P_y and the control (u_x, u_y); (x, y, x', y').
Eigen::Vector4d planar_drag_derivative(const Eigen::Vector4d& s, double r_m, double theta_dot_rad_s,
                                       double drag_accel_m_s2, const Eigen::Vector2d& control_m_s2);

}  // namespace orbitlab::relative
