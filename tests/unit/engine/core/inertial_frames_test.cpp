#include "engine/core/inertial_frames.h"

#include <gtest/gtest.h>

#include <Eigen/Geometry>

namespace orbitlab::frames {
namespace {

// Vallado, "Fundamentals of Astrodynamics and Applications" (4th ed.), Examples 3-14/3-15:
// 2004-04-06 07:51:28.386009 UTC (TT - UTC = 64.184 s), precession angles ζ = 0.0273055°,
// θ = 0.0237306°, z = 0.0273059°. His IAU-76/FK5 reduction precesses the vector he lists as
// r_GCRF (it carries no frame bias), so that is the input here; r_MOD is printed to 0.1 mm
// (1e-7 km), v to 1e-9 km/s, and the tolerance is three of those digits.
TEST(InertialFrames, PrecessionReproducesValladosExample) {
  const time::JulianDate utc = time::julian_date({2004, 4, 6, 7, 51, 28.386009});
  const Eigen::Matrix3d p = eme2000_to_mean_of_date(time::utc_to_tt(utc));
  const Eigen::Vector3d r_in(5102.50895790, 6123.01140070, 6378.13692820), v_in(-4.7432201570, 0.7905364970, 5.5337557270);
  const Eigen::Vector3d r_mod = p * r_in, v_mod = p * v_in;
  EXPECT_NEAR(r_mod.x(), 5094.0283745, 3e-7);
  EXPECT_NEAR(r_mod.y(), 6127.8708164, 3e-7);
  EXPECT_NEAR(r_mod.z(), 6380.2485164, 3e-7);
  EXPECT_NEAR(v_mod.x(), -4.746263052, 3e-9);
  EXPECT_NEAR(v_mod.y(), 0.786014045, 3e-9);
  EXPECT_NEAR(v_mod.z(), 5.531790562, 3e-9);
  EXPECT_NEAR((p * p.transpose() - Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff(), 0, 1e-15);
  EXPECT_NEAR(p.determinant(), 1, 1e-15);
}

TEST(InertialFrames, NoPrecessionAtJ2000AndFiftyArcsecondsAYearAfter) {
  const time::JulianDate j2000{time::kJulianDateJ2000, 0};
  EXPECT_NEAR((eme2000_to_mean_of_date(j2000) - Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff(), 0, 1e-16);
  // A year on, the equinox has moved ~50.3" along the ecliptic: the angle of the rotation.
  const Eigen::AngleAxisd year(eme2000_to_mean_of_date(j2000.plus_seconds(365.25 * 86400)));
  EXPECT_NEAR(year.angle() / (3.14159265358979323846 / 180 / 3600), 50.29, 0.05);
}

// The bias is the IERS Conventions' three small rotations (TN 36, eq. 5.21): to first order
// B12 = dα0, B13 = -ξ0, B23 = -η0 and B antisymmetric about I (second-order terms ~1e-15);
// sub-metre at LEO.
TEST(InertialFrames, FrameBiasIsTheIersConstant) {
  const double mas = 3.14159265358979323846 / 180 / 3600 / 1000;
  const Eigen::Matrix3d b = gcrf_to_eme2000();
  EXPECT_NEAR(b(0, 1), -14.6 * mas, 1e-14);
  EXPECT_NEAR(b(0, 2), 16.617 * mas, 1e-14);
  EXPECT_NEAR(b(1, 2), 6.8192 * mas, 1e-14);
  EXPECT_NEAR((b + b.transpose() - 2 * Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff(), 0, 2e-14);
  EXPECT_NEAR((b * b.transpose() - Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff(), 0, 1e-15);
  EXPECT_NEAR((b * Eigen::Vector3d(7000e3, 0, 0) - Eigen::Vector3d(7000e3, 0, 0)).norm(), 0.75, 0.05);
}

}  // namespace
}  // namespace orbitlab::frames
