#include "engine/attitude/control_law.h"

#include <Eigen/Geometry>

namespace orbitlab::attitude {

namespace {

using Eigen::Matrix3d;
using Eigen::Vector3d;

Vector3d row(const Matrix3d& a, int i) { return a.row(i).transpose(); }

class Passive final : public AttitudeControlLaw {
 public:
  bool drives_wheels() const override { return false; }
  Vector3d torque(const ControlContext&) const override { return Vector3d::Zero(); }
};

// S0 (11), with the skew part (12): theta with [theta]x = (A0^T A - A^T A0) / 2.
class Law11 final : public AttitudeControlLaw {
 public:
  Law11(const ControlGains& k, const Matrix3d& a0) : k_(k), a0_(a0) {}
  Vector3d torque(const ControlContext& c) const override {
    const Matrix3d s = 0.5 * (a0_.transpose() * c.a - c.a.transpose() * a0_);
    const Vector3d theta(s(2, 1), s(0, 2), s(1, 0));
    return -k_.xi * k_.xi * c.inertia_kg_m2.cwiseProduct(theta) -
           2 * k_.xi * c.inertia_kg_m2.cwiseProduct(c.omega_rad_s - c.orbit_rate_rad_s * row(c.a, 1));
  }

 private:
  ControlGains k_;
  Matrix3d a0_;
};

// S0 (15).
class Law15 final : public AttitudeControlLaw {
 public:
  explicit Law15(const ControlGains& k) : k_(k) {}
  Vector3d torque(const ControlContext& c) const override {
    const Vector3d E2 = row(c.a, 1), E3 = row(c.a, 2);
    return k_.xi * k_.xi * c.inertia_kg_m2.cwiseProduct(Vector3d::UnitY().cross(E2) + E3.cross(Vector3d::UnitX())) -
           2 * k_.xi * c.inertia_kg_m2.cwiseProduct(c.omega_rad_s - c.orbit_rate_rad_s * E2);
  }

 private:
  ControlGains k_;
};

// S0 (17): no attitude information.
class Law17 final : public AttitudeControlLaw {
 public:
  explicit Law17(const ControlGains& k) : k_(k) {}
  Vector3d torque(const ControlContext& c) const override {
    return k_.k_h.cwiseProduct(c.h_n_m_s) - k_.k_omega.cwiseProduct(c.omega_rad_s - c.orbit_rate_rad_s * Vector3d::UnitY());
  }

 private:
  ControlGains k_;
};

// S0 (19).
class Law19 final : public AttitudeControlLaw {
 public:
  explicit Law19(const ControlGains& k) : k_(k) {}
  Vector3d torque(const ControlContext& c) const override {
    const Vector3d E2 = row(c.a, 1), E3 = row(c.a, 2);
    return k_.k_a.cwiseProduct(Vector3d::UnitY().cross(E3) + E2.cross(Vector3d::UnitZ())) -
           k_.k_omega.cwiseProduct(c.omega_rad_s - c.orbit_rate_rad_s * E2) + k_.k_h.cwiseProduct(c.h_n_m_s);
  }

 private:
  ControlGains k_;
};

}  // namespace

std::unique_ptr<AttitudeControlLaw> make_control_law(ControlLaw law, const ControlGains& gains, const Matrix3d& a0) {
  switch (law) {
    case ControlLaw::kPassive: return std::make_unique<Passive>();
    case ControlLaw::kLaw11: return std::make_unique<Law11>(gains, a0);
    case ControlLaw::kLaw15: return std::make_unique<Law15>(gains);
    case ControlLaw::kLaw17: return std::make_unique<Law17>(gains);
    case ControlLaw::kLaw19: return std::make_unique<Law19>(gains);
  }
  return std::make_unique<Passive>();
}

}  // namespace orbitlab::attitude
