#pragma once
// S0's full model (section 2): the centre of mass in the Greenwich frame (the orbit force model:
// 16x16 gravity, drag in the co-rotating GOST atmosphere) coupled with the rotational motion:
// Euler equations (10) with gravity-gradient, aerodynamic (cylinder + panels) and control
// torques, Poisson equations (2) for the first two rows of B (body -> Greenwich; the third row is
// their cross product), and the wheel momentum (9) with optional wheel limits.
// State (18): r, v (Greenwich, m, m/s), omega (body, rad/s), rows b1, b2 of B, H (N m s).

#include <memory>
#include <optional>

#include <Eigen/Core>

#include "engine/attitude/gyrostat.h"
#include "engine/orbit/force_model.h"

namespace orbitlab::attitude {

using Vector18 = Eigen::Matrix<double, 18, 1>;
// The rotational part of the state, omega, b1, b2, H: the last 12 components of Vector18.
using Vector12 = Eigen::Matrix<double, 12, 1>;

// The centre of mass at one instant as the rotational motion sees it: Greenwich position and
// velocity and the atmospheric density there.
struct OrbitPoint {
  Eigen::Vector3d r;
  Eigen::Vector3d v;
  double density;
};

// S0 section 2: cylinder of radius R and length L along x1, two panels of total area S_b in the
// x1x3 plane; pressure centres at (x_c, 0, 0) and (x_b, 0, 0).
struct SpacecraftShape {
  double radius_m = 1.3;
  double length_m = 5.0;
  double panel_area_m2 = 33.0;
  double panel_centre_m = -1.0;  // x_b
  double body_centre_m = 0.3;    // x_c
};

struct WheelLimits {
  std::optional<double> max_momentum_n_m_s;  // per axis
  std::optional<double> max_torque_n_m;      // per axis
};

struct FullModelSettings {
  Eigen::Vector3d inertia_kg_m2 = Eigen::Vector3d(2600, 11100, 10900);
  SpacecraftShape shape;
  ControlGains gains;
  std::optional<Angles> reference_a0;  // law (11): the matrix A0 by its angles
  WheelLimits limits;
  double orbit_rate_rad_s = 0;         // omega_0 used by the laws (S0: mean motion at t = 0)
  bool aerodynamic_torque = true;      // off: the torque-free-of-aero variant (S0 section 3 partials)
};


struct FullModelOutputs {
  Angles angles;
  Eigen::Vector3d omega;
  Eigen::Vector3d h;
  Eigen::Vector3d control_torque;
  Eigen::Vector3d aero_torque;
  Eigen::Vector3d gravity_torque;
};

class FullModel {
 public:
  FullModel(const orbit::ForceModel& forces, FullModelSettings settings, ControlLaw law);

  // Initial state from the orbit (ECI at t = 0), the attitude relative to the orbital frame
  // (angles) and the body rates and wheel momentum.
  Vector18 initial_state(const frames::State& orbit_eci, const Angles& angles,
                         const Eigen::Vector3d& omega, const Eigen::Vector3d& h) const;
  // Initial state with A = A0 given as a matrix (law 11 starts at B(0) = C(0) A0).
  Vector18 initial_state(const frames::State& orbit_eci, const Eigen::Matrix3d& a,
                         const Eigen::Vector3d& omega, const Eigen::Vector3d& h) const;

  // The coupled system (S0's single integration of orbit and attitude).
  Vector18 derivative(double t, const Vector18& x) const;
  FullModelOutputs outputs(double t, const Vector18& x) const;
  // The same, with the atmospheric density at the spacecraft already known.
  FullModelOutputs outputs(double t, const Vector18& x, double density) const;
  // The rotational motion alone, driven by a centre of mass integrated on its own (multi-rate):
  // (10), (2) and (9) with the orbit given. derivative() is this plus the orbit's equations.
  Vector12 attitude_derivative(const OrbitPoint& orbit, const Vector12& y) const;
  FullModelOutputs outputs(const OrbitPoint& orbit, const Vector12& y) const;
  // The orbit point of a Greenwich state at t (the density from the force model).
  OrbitPoint orbit_point(double t, const Eigen::Vector3d& r, const Eigen::Vector3d& v) const;
  // Gram-Schmidt on the B rows after a step (RK4 does not keep B orthogonal).
  static void orthonormalise(Vector18& x);
  static void orthonormalise(Vector12& y);

  // Orbital -> Greenwich (columns E1, E2, E3) from the Greenwich state; E2 along the absolute
  // orbital angular momentum.
  static Eigen::Matrix3d orbital_to_greenwich(const Eigen::Vector3d& r, const Eigen::Vector3d& v);
  static Angles angles_from(const Eigen::Matrix3d& a);
  // A = C^T B of a state (body -> orbital).
  static Eigen::Matrix3d attitude_matrix(const Vector18& x);
  // Body -> mean-of-date inertial frame at t (B rotated out of the Greenwich frame): the
  // attitude an AEM reports.
  Eigen::Matrix3d body_to_inertial(double t, const Vector18& x) const;
  Eigen::Matrix3d body_to_inertial(double t, const Vector12& y) const;

 private:
  Eigen::Vector3d control(const Eigen::Matrix3d& a, const Eigen::Vector3d& omega,
                          const Eigen::Vector3d& h) const;
  FullModelOutputs torques(const OrbitPoint& orbit, const Vector12& y) const;

  const orbit::ForceModel& forces_;
  FullModelSettings settings_;
  std::shared_ptr<const AttitudeControlLaw> law_;  // shared: a FullModel is copyable
  Eigen::Matrix3d a0_;
};

}  // namespace orbitlab::attitude
