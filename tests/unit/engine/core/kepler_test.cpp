#include "engine/core/kepler.h"

#include <cmath>

#include <gtest/gtest.h>

#include "engine/core/constants.h"

namespace orbitlab::kepler {
namespace {

using constants::kDegToRad;
constexpr double kMu = constants::kEarthMu_m3_s2;

double angle_diff(double a, double b) { return std::remainder(a - b, 2 * constants::kPi); }

struct Case {
  double a_km, e, i_deg, raan_deg, argp_deg, u_deg;
};

class KeplerRoundTrip : public ::testing::TestWithParam<Case> {};

// Elements -> state -> elements must reproduce the input: to 1e-9 relative in a and 1e-10 rad in
// the angles (double precision leaves ~1e-15; the slack covers the atan2 conditioning).
TEST_P(KeplerRoundTrip, ElementsSurviveStateConversion) {
  const Case c = GetParam();
  Elements in;
  in.semi_major_axis_m = c.a_km * 1e3;
  in.eccentricity = c.e;
  in.inclination_rad = c.i_deg * kDegToRad;
  in.raan_rad = c.raan_deg * kDegToRad;
  in.arg_perigee_rad = c.argp_deg * kDegToRad;
  in.arg_latitude_rad = c.u_deg * kDegToRad;
  const Elements out = elements_from_state(state_from_elements(in, kMu), kMu);
  EXPECT_NEAR(out.semi_major_axis_m / in.semi_major_axis_m, 1.0, 1e-9);
  EXPECT_NEAR(out.eccentricity, in.eccentricity, 1e-10);
  EXPECT_NEAR(out.inclination_rad, in.inclination_rad, 1e-10);
  EXPECT_NEAR(angle_diff(out.arg_latitude_rad, in.arg_latitude_rad), 0.0, 1e-10);
  if (c.i_deg > 0) {
    EXPECT_NEAR(angle_diff(out.raan_rad, in.raan_rad), 0.0, 1e-10);
  }
  if (c.e > 0) {
    EXPECT_NEAR(angle_diff(out.arg_perigee_rad, in.arg_perigee_rad), 0.0, 1e-8);
  }
}

INSTANTIATE_TEST_SUITE_P(
    OrbitShapes, KeplerRoundTrip,
    ::testing::Values(Case{6803.137, 0.0036, 63.0, 164.0, 53.5, 0.0},   // seed 000 orbit
                      Case{6878.137, 0.0, 51.6, 10.0, 0.0, 47.5},       // circular
                      Case{26553.0, 0.74, 63.4, 0.0, 270.0, 200.0},     // Molniya
                      Case{24400.0, 0.73, 51.6, 0.0, 0.0, 359.0},       // GTO near perigee
                      Case{7000.0, 0.01, 0.0, 0.0, 30.0, 100.0},        // equatorial
                      Case{7000.0, 0.05, 98.0, 300.0, 120.0, 181.0}));  // retrograde

// The state at perigee of an orbit with given a, e lies at a(1-e) with the vis-viva speed.
TEST(KeplerState, PerigeeRadiusAndVisViva) {
  Elements el;
  el.semi_major_axis_m = 7.0e6;
  el.eccentricity = 0.1;
  el.inclination_rad = 0.5;
  el.arg_perigee_rad = 1.0;
  el.arg_latitude_rad = 1.0;  // nu = 0
  const CartesianState s = state_from_elements(el, kMu);
  EXPECT_NEAR(s.r_m.norm(), 6.3e6, 1e-6);
  EXPECT_NEAR(s.v_m_s.norm(), std::sqrt(kMu * (2 / 6.3e6 - 1 / 7.0e6)), 1e-9);
  EXPECT_NEAR(s.r_m.dot(s.v_m_s), 0.0, 1e-3);
}

TEST(KeplerState, AscendingNodeIsOnTheNodeLine) {
  Elements el;
  el.semi_major_axis_m = 6.8e6;
  el.eccentricity = 0.003;
  el.inclination_rad = 63 * kDegToRad;
  el.raan_rad = 164 * kDegToRad;
  el.arg_perigee_rad = 53.5 * kDegToRad;
  el.arg_latitude_rad = 0;
  const CartesianState s = state_from_elements(el, kMu);
  EXPECT_NEAR(s.r_m.z(), 0.0, 1e-6);
  EXPECT_GT(s.v_m_s.z(), 0.0);
  EXPECT_NEAR(std::atan2(s.r_m.y(), s.r_m.x()), angle_diff(164 * kDegToRad, 0), 1e-12);
}

TEST(KeplerPropagation, AnomaliesRoundTripAndOnePeriodReturnsToTheStart) {
  for (double e : {0.0, 0.1, 0.74, 0.95}) {
    for (double nu : {0.1, 1.5, 3.0, -2.0}) {
      EXPECT_NEAR(std::remainder(true_from_mean_anomaly(mean_from_true_anomaly(nu, e), e) - nu, 2 * constants::kPi), 0.0, 1e-12);
    }
  }
  Elements el;
  el.semi_major_axis_m = 26553e3;
  el.eccentricity = 0.74;
  el.inclination_rad = 1.1;
  el.arg_perigee_rad = 4.7;
  el.arg_latitude_rad = 5.0;
  const CartesianState s = state_from_elements(el, kMu);
  const double period = 2 * constants::kPi * std::sqrt(std::pow(el.semi_major_axis_m, 3) / kMu);
  const CartesianState back = propagate_kepler(s, kMu, period);
  EXPECT_LT((back.r_m - s.r_m).norm(), 1e-3);
  const CartesianState half = propagate_kepler(s, kMu, period / 2);
  EXPECT_GT((half.r_m - s.r_m).norm(), 1e6);
}

}  // namespace
}  // namespace orbitlab::kepler
