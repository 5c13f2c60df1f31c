#pragma once
// The perturbing accelerations on a centre of mass as one small interface (Orekit's ForceModel,
// Tudat's acceleration settings -> factory): each model reads what it needs from a context the
// force model fills once per evaluation (the Sun's and Moon's positions, the density), and the
// force model sums whatever its list holds. Adding a force = a settings field in
// ForceModelSettings, a class here, a case in make_perturbations, and its test
// (tests/unit/engine/orbit/acceleration_model_test.cpp).

#include <memory>
#include <vector>

#include <Eigen/Core>

namespace orbitlab::orbit {

struct ForceModelSettings;

// What an evaluation knows: t after the epoch, the state in ECI, the third bodies' positions in
// ECI (zero unless some model needs them) and the atmospheric density (0 unless needed).
struct AccelerationContext {
  double t_s;
  const Eigen::Vector3d& r_eci_m;
  const Eigen::Vector3d& v_eci_m_s;
  const Eigen::Vector3d& sun_eci_m;
  const Eigen::Vector3d& moon_eci_m;
  double density_kg_m3;
};

class AccelerationModel {
 public:
  // Which parts of the context the model reads: the force model computes only those.
  struct Needs {
    bool sun = false, moon = false, density = false;
  };
  virtual ~AccelerationModel() = default;
  virtual Needs needs() const = 0;
  virtual Eigen::Vector3d acceleration(const AccelerationContext& context) const = 0;
};

// A third body's tidal attraction (point masses; the difference of its pull on the spacecraft
// and on the Earth).
class ThirdBodyAttraction final : public AccelerationModel {
 public:
  enum class Body { kSun, kMoon };
  explicit ThirdBodyAttraction(Body body);
  Needs needs() const override;
  Eigen::Vector3d acceleration(const AccelerationContext& context) const override;

 private:
  Body body_;
  double mu_m3_s2_;
};

// Drag in an atmosphere that co-rotates with the Earth: -1/2 rho (C_D A / m) |v_rel| v_rel.
class AtmosphericDrag final : public AccelerationModel {
 public:
  explicit AtmosphericDrag(double cd_area_over_mass_m2_kg) : cd_area_over_mass_m2_kg_(cd_area_over_mass_m2_kg) {}
  Needs needs() const override { return {false, false, true}; }
  Eigen::Vector3d acceleration(const AccelerationContext& context) const override;

 private:
  double cd_area_over_mass_m2_kg_;
};

// The perturbations the settings ask for, in the order they are summed (Sun, Moon, drag).
std::vector<std::unique_ptr<AccelerationModel>> make_perturbations(const ForceModelSettings& settings);

}  // namespace orbitlab::orbit
