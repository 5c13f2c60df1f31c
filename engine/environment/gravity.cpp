#include "engine/environment/gravity.h"

#include <cmath>

#include "engine/core/constants.h"

namespace orbitlab::environment {

using Eigen::Vector3d;

Vector3d PointMassGravity::acceleration(const Vector3d& r) const {
  const double rn = r.norm();
  return -mu_ / (rn * rn * rn) * r;
}

double PointMassGravity::potential(const Vector3d& r) const { return mu_ / r.norm(); }

// U = mu/r * (1 - J2 (R/r)^2 P2(z/r)), P2(s) = (3 s^2 - 1)/2; a = grad U.
Vector3d J2Gravity::acceleration(const Vector3d& r) const {
  const double r2 = r.squaredNorm();
  const double rn = std::sqrt(r2);
  const double z2_r2 = r.z() * r.z() / r2;
  const double central = -mu_ / (r2 * rn);
  const double k = -1.5 * j2_ * mu_ * radius_ * radius_ / (r2 * r2 * rn);
  return central * r + k * Vector3d(r.x() * (1.0 - 5.0 * z2_r2), r.y() * (1.0 - 5.0 * z2_r2),
                                    r.z() * (3.0 - 5.0 * z2_r2));
}

double J2Gravity::potential(const Vector3d& r) const {
  const double r2 = r.squaredNorm();
  const double rn = std::sqrt(r2);
  const double p2 = 1.5 * r.z() * r.z() / r2 - 0.5;
  return mu_ / rn * (1.0 - j2_ * radius_ * radius_ / r2 * p2);
}

GravitySettings earth_gravity_settings(GravityKind kind) {
  return GravitySettings{kind, constants::kEarthMu_m3_s2, constants::kEarthGravityRadius_m,
                         constants::kEarthJ2};
}

std::unique_ptr<GravityModel> make_gravity(const GravitySettings& s) {
  switch (s.kind) {
    case GravityKind::kPointMass:
      return std::make_unique<PointMassGravity>(s.mu_m3_s2);
    case GravityKind::kJ2:
      return std::make_unique<J2Gravity>(s.mu_m3_s2, s.reference_radius_m, s.j2);
  }
  return nullptr;
}

}  // namespace orbitlab::environment
