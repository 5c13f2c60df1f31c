#pragma once
// S0's attitude control laws as one interface: a law turns the attitude (A, body -> orbital),
// the body rates and the wheels' momentum into the control torque M_c the gyro system applies
// (S0 (9): H' = H x omega - M_c). The simplified and the full model both hold one law made by
// make_control_law and never name a concrete one. Adding a law = a ControlLaw value, a class in
// control_law.cpp, a case in make_control_law, and its test.

#include <memory>

#include <Eigen/Core>

namespace orbitlab::attitude {

// The laws of S0 — one engine enum for every layer (the proto's law maps to it once).
enum class ControlLaw {
  kPassive,  // h = 0 and no torque
  kLaw11,    // S0 (11)-(12): toward a given A0, xi^2 I theta(A0, A) - 2 xi I (omega - omega_0 E2)
  kLaw15,    // S0 (15): xi^2 I (e2 x E2 + E3 x e1) - 2 xi I (omega - omega_0 E2)
  kLaw17,    // S0 (17): K_h H - K_omega (omega - omega_0 e2), no attitude information
  kLaw19,    // S0 (19): K_a (e2 x E3 + E2 x e3) - K_omega (omega - omega_0 E2) + K_h H
};

// Gains (diagonal matrices as vectors).
struct ControlGains {
  Eigen::Vector3d k_omega = Eigen::Vector3d::Zero();  // N m s
  Eigen::Vector3d k_h = Eigen::Vector3d::Zero();      // s^-1
  Eigen::Vector3d k_a = Eigen::Vector3d::Zero();      // N m
  double xi = 0;                                      // s^-1, laws (11) and (15)
};

// What a law may read at one instant.
struct ControlContext {
  const Eigen::Matrix3d& a;  // a_ij = E_i . e_j (orbital axes in body axes are A's rows)
  const Eigen::Vector3d& omega_rad_s;
  const Eigen::Vector3d& h_n_m_s;
  const Eigen::Vector3d& inertia_kg_m2;
  double orbit_rate_rad_s;
};

class AttitudeControlLaw {
 public:
  virtual ~AttitudeControlLaw() = default;
  // False for the passive gyrostat: no torque, and the wheels' momentum stays as it is.
  virtual bool drives_wheels() const { return true; }
  virtual Eigen::Vector3d torque(const ControlContext& context) const = 0;
};

// `a0`: law (11)'s target attitude A0 (unused by the others).
std::unique_ptr<AttitudeControlLaw> make_control_law(ControlLaw law, const ControlGains& gains,
                                                     const Eigen::Matrix3d& a0 = Eigen::Matrix3d::Identity());

}  // namespace orbitlab::attitude
