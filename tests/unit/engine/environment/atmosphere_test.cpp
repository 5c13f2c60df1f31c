#include "engine/environment/atmosphere.h"

#include <cmath>
#include <fstream>
#include <sstream>
#include <string>

#include <gtest/gtest.h>

namespace orbitlab::environment {
namespace {

GostAtmosphere gost(double f10_7, double f81, double kp) {
  SpaceWeather weather;
  weather.f10_7 = f10_7;
  weather.f81 = f81;
  weather.kp = kp;
  return GostAtmosphere(weather);
}

int level_of(double f0) {
  for (int k = 0; k < 7; ++k) {
    if (GostAtmosphere::kLevels[k] == f0) return k;
  }
  return -1;
}

// GOST R 25645.166-2004 control Tables 4-9: night density (3 significant digits) and the height
// factors K0'..K4' (3 decimals) at 120..1500 km x 7 levels. Tolerances: 0.5 % for rho_night (the
// rounding of a 3-digit value near 1.00) and 0.001 for the factors (rounding 0.0005 plus the
// standard's own 4-digit printing of some coefficients; shared/data README: max misfit 0.0009).
TEST(GostAtmosphere, ReproducesControlTables4To9) {
  std::ifstream file(ORBITLAB_TEST_DATA_DIR "/gost_r_25645_166_2004_control_tables4_9.csv");
  ASSERT_TRUE(file.good());
  const GostAtmosphere model = gost(150, 150, 3);
  std::string line;
  int rows = 0;
  while (std::getline(file, line)) {
    if (line.empty() || line[0] == '#' || line[0] == 'h') continue;
    std::stringstream in(line);
    double values[8];
    char comma;
    for (int k = 0; k < 8; ++k) {
      in >> values[k];
      if (k < 7) in >> comma;
    }
    const double h = values[0];
    const auto f = model.factors(h, level_of(values[1]));
    SCOPED_TRACE("h = " + std::to_string(h) + " km, F0 = " + std::to_string(values[1]));
    EXPECT_NEAR(f.rho_night / values[2], 1.0, 5e-3);
    EXPECT_NEAR(f.k0p, values[3], 1e-3);
    EXPECT_NEAR(f.k1p, values[4], 1e-3);
    EXPECT_NEAR(f.k2p, values[5], 1e-3);
    EXPECT_NEAR(f.k3p, values[6], 1e-3);
    EXPECT_NEAR(f.k4p, values[7], 1e-3);
    ++rows;
  }
  EXPECT_EQ(rows, 70 * 7);
}

struct FullCase {
  double h, f10_7, f81, kp, day, cos_phi, rho, tolerance;
};

// shared/data README section 2, full-model values computed from the same tables (5 significant
// digits, so 1e-4 relative). The 1200 km / F0 = 200 value was evidently computed with the
// transcribed d4 = -4.27908e-13 rather than the corrected -4.24908e-13 that reproduces control
// Table 7 (used here): the d4 difference raises K2 by 3e-15 * 1200^4 * A(80) = 5.4e-4, i.e. the
// density by 2.7e-4, which is the offset found; that case gets 3e-4.
class GostFullModel : public ::testing::TestWithParam<FullCase> {};

TEST_P(GostFullModel, MatchesTheReferenceValues) {
  const FullCase c = GetParam();
  EXPECT_NEAR(gost(c.f10_7, c.f81, c.kp).density_at(c.h, c.day, c.cos_phi) / c.rho, 1.0, c.tolerance);
}

INSTANTIATE_TEST_SUITE_P(
    Cases, GostFullModel,
    ::testing::Values(FullCase{400, 150, 150, 3, 100, 1, 7.3203e-12, 1e-4},
                      FullCase{400, 150, 150, 3, 100, -1, 3.5610e-12, 1e-4},
                      FullCase{400, 150, 150, 0, 100, 0, 3.4788e-12, 1e-4},
                      FullCase{400, 70, 75, 1, 172, 1, 1.4947e-12, 1e-4},
                      FullCase{400, 250, 250, 4, 300, 1, 1.9049e-11, 1e-4},
                      FullCase{200, 150, 150, 3, 100, 1, 3.5519e-10, 1e-4},
                      FullCase{800, 150, 150, 3, 100, 1, 4.2990e-14, 1e-4},
                      FullCase{1200, 200, 200, 2, 80, 0.5, 3.0577e-15, 3e-4}));

TEST(GostAtmosphere, DecreasesWithHeightAndGrowsWithSolarFlux) {
  const GostAtmosphere model = gost(150, 150, 2.6667);
  double previous = model.density_at(120, 264, 0.3);
  for (double h = 125; h <= 1500; h += 5) {
    const double rho = model.density_at(h, 264, 0.3);
    EXPECT_LT(rho, previous) << h;
    previous = rho;
  }
  EXPECT_GT(gost(200, 150, 2.6667).density_at(400, 264, 0.3), model.density_at(400, 264, 0.3));
  EXPECT_GT(gost(200, 200, 2.6667).density_at(400, 264, 0.3), model.density_at(400, 264, 0.3));
  EXPECT_GT(gost(150, 150, 5).density_at(400, 264, 0.3), model.density_at(400, 264, 0.3));
  EXPECT_THROW(model.density_at(100, 264, 0.3), std::domain_error);
}

TEST(GostAtmosphere, LevelsKpAndBulgeGeometry) {
  EXPECT_EQ(GostAtmosphere::level_index(150), 3);
  EXPECT_EQ(GostAtmosphere::level_index(80), 0);
  EXPECT_EQ(GostAtmosphere::level_index(213), 5);    // nearest is 200
  EXPECT_EQ(GostAtmosphere::level_index(225), 6);    // tie goes up
  EXPECT_NEAR(kp_from_ap(12), 2.6667, 1e-4);         // S0: Ap = 12
  EXPECT_NEAR(kp_from_ap(15), 3.0, 1e-12);
  EXPECT_NEAR(kp_from_ap(13.5), 2.8333, 1e-4);
  EXPECT_THROW(kp_from_ap(-1), std::invalid_argument);
  // A point at the bulge apex: right ascension alpha + phi1, declination delta; the Sun given
  // Earth-fixed (right ascension minus the sidereal angle).
  const double alpha = 1.0, delta = 0.3, gmst = 0.4, lag = 0.5;
  const Eigen::Vector3d sun_ecef(std::cos(delta) * std::cos(alpha - gmst), std::cos(delta) * std::sin(alpha - gmst),
                                 std::sin(delta));
  const double beta = alpha - gmst + lag;
  const Eigen::Vector3d apex(std::cos(delta) * std::cos(beta), std::cos(delta) * std::sin(beta), std::sin(delta));
  EXPECT_NEAR(GostAtmosphere::cos_bulge_angle(7e6 * apex, 1.5e11 * sun_ecef, lag), 1.0, 1e-15);
  EXPECT_NEAR(GostAtmosphere::cos_bulge_angle(-7e6 * apex, 1.5e11 * sun_ecef, lag), -1.0, 1e-15);
  // 90 degrees away from the apex in longitude, on the equator: cos(phi) = 0 when delta = 0.
  const Eigen::Vector3d equinox_sun(std::cos(alpha - gmst), std::sin(alpha - gmst), 0);
  const Eigen::Vector3d side(std::cos(beta + 1.5707963267948966), std::sin(beta + 1.5707963267948966), 0);
  EXPECT_NEAR(GostAtmosphere::cos_bulge_angle(7e6 * side, 1.5e11 * equinox_sun, lag), 0.0, 1e-15);
}

// Vallado Table 8-4 values and the continuity of the bands: within 1e-4 at every boundary from
// 30 km up; the 25 km boundary of the table itself jumps by 0.14 %.
TEST(ExponentialAtmosphere, TableValuesAndContinuity) {
  const ExponentialAtmosphere model;
  EXPECT_NEAR(model.density_at(400) / 3.725e-12, 1.0, 1e-12);
  EXPECT_NEAR(model.density_at(450) / 1.585e-12, 1.0, 1e-12);
  EXPECT_NEAR(model.density_at(25 - 1e-9) / model.density_at(25), 1.0, 2e-3);
  for (double base : {30.0, 100.0, 120.0, 150.0, 400.0, 600.0, 1000.0}) {
    EXPECT_NEAR(model.density_at(base - 1e-9) / model.density_at(base), 1.0, 1e-4) << base;
  }
  EXPECT_EQ(make_atmosphere({AtmosphereKind::kNone, {}}), nullptr);
}

}  // namespace
}  // namespace orbitlab::environment
