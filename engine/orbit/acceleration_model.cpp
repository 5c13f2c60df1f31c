#include "engine/orbit/acceleration_model.h"

#include <Eigen/Geometry>

#include "engine/core/frames.h"
#include "engine/environment/ephemeris.h"
#include "engine/orbit/force_model.h"

namespace orbitlab::orbit {

using Eigen::Vector3d;

namespace {
const Vector3d kEarthRate(0, 0, frames::kEarthRotationRate_rad_s);
}  // namespace

ThirdBodyAttraction::ThirdBodyAttraction(Body body)
    : body_(body), mu_m3_s2_(body == Body::kSun ? environment::kSunMu_m3_s2 : environment::kMoonMu_m3_s2) {}

AccelerationModel::Needs ThirdBodyAttraction::needs() const { return {body_ == Body::kSun, body_ == Body::kMoon, false}; }

Vector3d ThirdBodyAttraction::acceleration(const AccelerationContext& c) const {
  return environment::third_body_acceleration(mu_m3_s2_, body_ == Body::kSun ? c.sun_eci_m : c.moon_eci_m, c.r_eci_m);
}

Vector3d AtmosphericDrag::acceleration(const AccelerationContext& c) const {
  const Vector3d v_rel = c.v_eci_m_s - kEarthRate.cross(c.r_eci_m);
  return -(0.5 * c.density_kg_m3 * cd_area_over_mass_m2_kg_ * v_rel.norm() * v_rel);
}

std::vector<std::unique_ptr<AccelerationModel>> make_perturbations(const ForceModelSettings& s) {
  std::vector<std::unique_ptr<AccelerationModel>> models;
  if (s.sun) models.push_back(std::make_unique<ThirdBodyAttraction>(ThirdBodyAttraction::Body::kSun));
  if (s.moon) models.push_back(std::make_unique<ThirdBodyAttraction>(ThirdBodyAttraction::Body::kMoon));
  if (s.drag) models.push_back(std::make_unique<AtmosphericDrag>(s.drag->cd_area_over_mass_m2_kg));
  return models;
}

}  // namespace orbitlab::orbit
