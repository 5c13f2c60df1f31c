#pragma once
// Earth gravity models: an interface, a settings value and a factory (spec/style.md).
// Potential U follows the geodesy sign convention (U > 0, acceleration = grad U), so the
// specific orbital energy is v^2/2 - U.

#include <memory>

#include <Eigen/Core>

namespace orbitlab::environment {

class GravityModel {
 public:
  virtual ~GravityModel() = default;
  virtual Eigen::Vector3d acceleration(const Eigen::Vector3d& r_m) const = 0;
  virtual double potential(const Eigen::Vector3d& r_m) const = 0;
  virtual double mu() const = 0;
};

class PointMassGravity final : public GravityModel {
 public:
  explicit PointMassGravity(double mu_m3_s2) : mu_(mu_m3_s2) {}
  Eigen::Vector3d acceleration(const Eigen::Vector3d& r_m) const override;
  double potential(const Eigen::Vector3d& r_m) const override;
  double mu() const override { return mu_; }

 private:
  double mu_;
};

// Point mass plus the second zonal harmonic, in a frame whose z axis is the Earth's axis.
class J2Gravity final : public GravityModel {
 public:
  J2Gravity(double mu_m3_s2, double reference_radius_m, double j2)
      : mu_(mu_m3_s2), radius_(reference_radius_m), j2_(j2) {}
  Eigen::Vector3d acceleration(const Eigen::Vector3d& r_m) const override;
  double potential(const Eigen::Vector3d& r_m) const override;
  double mu() const override { return mu_; }

 private:
  double mu_, radius_, j2_;
};

enum class GravityKind { kPointMass, kJ2 };

struct GravitySettings {
  GravityKind kind = GravityKind::kJ2;
  double mu_m3_s2;
  double reference_radius_m;
  double j2;
};

// EGM96 constants (engine/core/constants.h) with the chosen kind.
GravitySettings earth_gravity_settings(GravityKind kind);

std::unique_ptr<GravityModel> make_gravity(const GravitySettings& settings);

}  // namespace orbitlab::environment
