// Validation of seed 001 (Shcherbakov), chapter 2: the nominal inspection trajectory's initial
// velocity by energy matching (2.8) against the Hill ellipse (2.9), Tables 2.1 and 2.2, and the
// critical arguments of latitude (2.12).
//
// Constants: R_E = 6371.0 km and mu = 398600.4418 km^3/s^2 (the thesis's; with WGS-84's
// 6378.137 km as the radius every row misses by 7 or more units of the last digit). Eccentric
// rows: the target at perigee (true anomaly 0, so r' = 0), not at the theta_0 = 20 deg of the text.
// Tolerance: one unit of the last printed digit plus 0.5e-4 m/s — the thesis truncates some
// entries and rounds others (e.g. Hill's -0.554258 m/s is printed -0.5542).
// Misprints found: in most rows the columns headed y0' and y0x' are swapped (the first holds the
// Hill value); the test accepts either order per row and counts the swaps. Delta for e = 0.01,
// H = 1000 km, x0 = 500 m is printed 0.0055; the printed velocities give 0.0050.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <utility>
#include <vector>

#include <gtest/gtest.h>

#include "engine/core/constants.h"
#include "engine/relative/inspection.h"

namespace orbitlab::relative {
namespace {

using Eigen::Vector3d;

struct PrintedRow {
  double x0_m;
  double first, second, delta;  // as printed: "y0'", "y0x'", Delta y0' (m/s)
};

struct Computed {
  double energy_matched, hill;
};

Computed design(double perigee_altitude_km, double e, double x0_m) {
  TargetOrbit o;
  o.perigee_altitude_m = perigee_altitude_km * 1e3;
  o.eccentricity = e;
  o.inclination_rad = 45 * constants::kDegToRad;
  o.arg_perigee_rad = 10 * constants::kDegToRad;
  o.arg_latitude_rad = o.arg_perigee_rad;  // at perigee
  const TargetPolar p = target_polar(o, kS1EarthMu_m3_s2);
  const Vector3d rho(x0_m, 0, 0);
  return {energy_matched_velocity(p, rho, 0, kS1EarthMu_m3_s2).y(), hill_velocity(p, rho).y()};
}

constexpr double kTolerance = 1.5e-4;

// Checks one printed block; returns how many rows print the two velocities in swapped order.
int check_block(double altitude_km, double e, const std::vector<PrintedRow>& rows,
                const std::vector<double>& delta_misprints = {}) {
  int swapped = 0;
  for (const PrintedRow& row : rows) {
    const Computed c = design(altitude_km, e, row.x0_m);
    const bool as_labelled = std::abs(row.first - c.energy_matched) <= kTolerance &&
                             std::abs(row.second - c.hill) <= kTolerance;
    const bool exchanged = std::abs(row.first - c.hill) <= kTolerance &&
                           std::abs(row.second - c.energy_matched) <= kTolerance;
    EXPECT_TRUE(as_labelled || exchanged)
        << "H " << altitude_km << " km, e " << e << ", x0 " << row.x0_m << " m: computed (2.8) "
        << c.energy_matched << ", (2.9) " << c.hill << "; printed " << row.first << ", " << row.second;
    if (exchanged && !as_labelled) ++swapped;
    const double delta = std::abs(c.energy_matched - c.hill);
    const bool misprint = std::find(delta_misprints.begin(), delta_misprints.end(), row.x0_m) != delta_misprints.end();
    if (!misprint) {
      EXPECT_NEAR(delta, row.delta, kTolerance) << "Delta at H " << altitude_km << ", e " << e << ", x0 " << row.x0_m;
    } else {
      EXPECT_GT(std::abs(delta - row.delta), 4e-4) << "the misprint at x0 " << row.x0_m << " is not one";
      EXPECT_NEAR(delta, std::abs(row.first - row.second), kTolerance);
    }
  }
  return swapped;
}

TEST(S1Table21, EnergyMatchedAndHillVelocitiesOnCircularOrbits) {
  int swapped = 0;
  swapped += check_block(500, 0, {{250, -0.5542, -0.5542, 0}, {500, -1.1085, -1.1085, 0},
                                  {1000, -2.2170, -2.2169, 1e-4}, {5000, -11.0851, -11.0831, 0.002},
                                  {10000, -22.1702, -22.1622, 0.008}});
  swapped += check_block(1000, 0, {{250, -0.4988, -0.4988, 0}, {500, -0.9976, -0.9976, 0},
                                   {1000, -1.9953, -1.9952, 1e-4}, {5000, -9.9765, -9.9748, 0.0017},
                                   {10000, -19.9531, -19.9463, 0.0068}});
  RecordProperty("rows_with_swapped_columns", swapped);
  // The 5 and 10 km rows at both altitudes; at 0.25-1 km the two agree within a unit of the
  // last digit, so either order fits.
  EXPECT_EQ(swapped, 4);
}

TEST(S1Table22, EnergyMatchedAndHillVelocitiesOnEccentricOrbits) {
  int swapped = 0;
  swapped += check_block(500, 0.01, {{250, -0.5570, -0.5542, 0.0028}, {500, -1.1140, -1.1085, 0.0055},
                                     {1000, -2.2170, -2.2281, 0.0111}, {5000, -11.0832, -11.1404, 0.0572},
                                     {10000, -22.1623, -22.2807, 0.1184}});
  swapped += check_block(1000, 0.01, {{250, -0.5013, -0.4988, 0.0025}, {500, -1.0026, -0.9976, 0.0055},
                                      {1000, -2.0053, -1.9953, 0.01}, {5000, -10.0263, -9.9749, 0.0513},
                                      {10000, -20.0526, -19.9465, 0.1061}},
                         {500});
  swapped += check_block(500, 0.02, {{250, -0.5598, -0.5543, 0.0055}, {500, -1.1195, -1.1085, 0.011},
                                     {1000, -2.2391, -2.217, 0.022}, {5000, -11.1954, -11.0836, 0.1118},
                                     {10000, -22.3908, -22.1631, 0.2276}});
  swapped += check_block(1000, 0.02, {{250, -0.5038, -0.4988, 0.0049}, {500, -1.0076, -0.9977, 0.0099},
                                      {1000, -2.0152, -1.9953, 0.0198}, {5000, -10.0758, -9.9753, 0.1005},
                                      {10000, -20.1516, -19.9472, 0.2044}});
  swapped += check_block(500, 0.05, {{250, -0.5679, -0.5544, 0.0135}, {500, -1.1359, -1.1088, 0.0271},
                                     {1000, -2.2718, -2.2176, 0.0542}, {5000, -11.3588, -11.0863, 0.2725},
                                     {10000, -22.7176, -22.1685, 0.5491}});
  swapped += check_block(1000, 0.05, {{250, -0.5111, -0.499, 0.0122}, {500, -1.0223, -0.9979, 0.0244},
                                      {1000, -2.0446, -1.9958, 0.0487}, {5000, -10.2229, -9.9778, 0.2451},
                                      {10000, -20.4458, -19.9521, 0.4937}});
  RecordProperty("rows_with_swapped_columns", swapped);
  EXPECT_EQ(swapped, 27);  // of 30: only e = 0.01, H = 500 km, x0 = 1000..10000 m print as labelled
}

// (2.12) and section 2.3: theta_0* for i = 51.6 deg (47.5, 132.5, 227.5, 312.5) and 63.4 deg
// (40.2, 139.8, 220.2, 319.8), to the printed 0.1 deg; the inclination limit 35.264 deg (printed
// 35.27, rounded up).
TEST(S1Section23, CriticalArgumentsOfLatitude) {
  const auto degrees = [](double i_deg) {
    std::vector<double> out;
    for (double t : critical_arguments_of_latitude(i_deg * constants::kDegToRad)) out.push_back(t * constants::kRadToDeg);
    return out;
  };
  const std::vector<double> i516 = degrees(51.6), i634 = degrees(63.4);
  const std::vector<double> printed516 = {47.5, 132.5, 227.5, 312.5}, printed634 = {40.2, 139.8, 220.2, 319.8};
  ASSERT_EQ(i516.size(), 4u);
  ASSERT_EQ(i634.size(), 4u);
  for (int k = 0; k < 4; ++k) {
    EXPECT_NEAR(i516[k], printed516[k], 0.05);
    EXPECT_NEAR(i634[k], printed634[k], 0.05);
  }
  EXPECT_EQ(degrees(35.27).size(), 4u);
  EXPECT_TRUE(degrees(35.26).empty());
  EXPECT_EQ(degrees(144.73).size(), 4u);
  EXPECT_TRUE(degrees(144.74).empty());
}

// Fig 2.14's initial velocity: rho0 = (5 km, 0, 0) on the 500 km circular orbit gives
// rho0' = (0, -11.08 m/s, 0) by (2.8).
TEST(S1Section23, Fig214InitialVelocity) {
  EXPECT_NEAR(design(500, 0, 5000).energy_matched, -11.08, 0.005);
}

}  // namespace
}  // namespace orbitlab::relative
