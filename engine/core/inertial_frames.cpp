#include "engine/core/inertial_frames.h"

#include <cmath>

#include "engine/core/constants.h"

namespace orbitlab::frames {

namespace {

constexpr double kArcsecondToRad = constants::kDegToRad / 3600.0;

// Frame rotations (a vector's components in a frame turned by `angle` about the axis).
Eigen::Matrix3d rotation_about_x(double angle) {
  const double c = std::cos(angle), s = std::sin(angle);
  Eigen::Matrix3d m;
  m << 1, 0, 0, 0, c, s, 0, -s, c;
  return m;
}
Eigen::Matrix3d rotation_about_y(double angle) {
  const double c = std::cos(angle), s = std::sin(angle);
  Eigen::Matrix3d m;
  m << c, 0, -s, 0, 1, 0, s, 0, c;
  return m;
}
Eigen::Matrix3d rotation_about_z(double angle) {
  const double c = std::cos(angle), s = std::sin(angle);
  Eigen::Matrix3d m;
  m << c, s, 0, -s, c, 0, 0, 0, 1;
  return m;
}

}  // namespace

Eigen::Matrix3d eme2000_to_mean_of_date(const time::JulianDate& tt) {
  const double t = time::julian_centuries_tt(tt);
  // Lieske's angles for the J2000 base epoch, arcseconds.
  const double zeta = ((0.017998 * t + 0.30188) * t + 2306.2181) * t * kArcsecondToRad;
  const double z = ((0.018203 * t + 1.09468) * t + 2306.2181) * t * kArcsecondToRad;
  const double theta = ((-0.041833 * t - 0.42665) * t + 2004.3109) * t * kArcsecondToRad;
  return rotation_about_z(-z) * rotation_about_y(theta) * rotation_about_z(-zeta);
}

Eigen::Matrix3d gcrf_to_eme2000() {
  constexpr double kMasToRad = kArcsecondToRad / 1000;
  const double d_alpha0 = -14.6 * kMasToRad, xi0 = -16.617 * kMasToRad, eta0 = -6.8192 * kMasToRad;
  return rotation_about_x(-eta0) * rotation_about_y(xi0) * rotation_about_z(d_alpha0);
}

}  // namespace orbitlab::frames
