#pragma once
// Gyrostat attitude in orbital orientation (S0 = Ignatov & Sazonov 2018), the simplified model of
// S0 sections 3, 5 and 6: circular orbit fixed in inertial space, gravity-gradient torque only.
// Frames (S0 section 2): body x1x2x3 (principal axes; e_i its unit vectors), orbital X1X2X3
// (X3 radial, X2 orbit normal; E_i), A = ||a_ij||, a_ij = E_i . e_j, parametrised by the angles
// gamma, delta, beta (rotations delta + pi/2 about X2, beta about the new X3, gamma about x1).
// State x = (omega_1..3 [rad/s, absolute, body axes], gamma, delta, beta [rad], h_1..3 [N m s]).

#include <Eigen/Core>

#include "engine/attitude/control_law.h"

namespace orbitlab::attitude {

using Vector9 = Eigen::Matrix<double, 9, 1>;
using Matrix9 = Eigen::Matrix<double, 9, 9>;

struct GyrostatParameters {
  Eigen::Vector3d inertia_kg_m2;  // I1, I2, I3
  double orbit_rate_rad_s;        // omega_0
};

// S0 section 2: I = diag(2600, 11100, 10900) kg m^2 and omega_0 of a circular orbit 425 km above
// 6378.137 km (mean of the 400 x 450 km orbit), 1.12514e-3 s^-1; S0 prints the rounded 1.125e-3.
GyrostatParameters seed000_gyrostat();

struct Angles {
  double gamma, delta, beta;
};

// A from the angles, S0 section 2 (its list prints a33 as a second "a23"; the formula used is
// a33 = -sin(delta) cos(gamma) - cos(delta) sin(beta) sin(gamma), see spec/physics.md).
Eigen::Matrix3d orbital_from_body(const Angles& angles);

// Right-hand side of S0 (4), (9), (16) with the chosen law: I omega' + omega x I omega =
// M_grav + M_c, M_grav = 3 omega_0^2 (E3 x I E3) in body axes; angle kinematics (4).
Vector9 simplified_derivative(const GyrostatParameters& p, const AttitudeControlLaw& law, const Vector9& x);
// The law's torque M_c at state x of the simplified model.
Eigen::Vector3d control_torque(const AttitudeControlLaw& law, const GyrostatParameters& p, const Vector9& x);

// Equilibria used by S0: (7) gamma = delta = beta = 0, omega = (0, omega_0, 0), H = 0 (stable
// for I1 < I3 < I2), and (20) gamma = -delta = pi/2, beta = 0, omega = (0, 0, -omega_0), H = 0.
Vector9 equilibrium_7(const GyrostatParameters& p);
Vector9 equilibrium_20(const GyrostatParameters& p);

}  // namespace orbitlab::attitude
