// Seed 001 section 2.2, figs 2.1 and 2.5-2.11: the shape and characteristic sizes of the nominal
// trajectory (2.8) by (1.1). The figures are drawings; the thesis states what they show, and
// these tests check those statements on the presets' inputs:
//  - fig 2.1: on a circular orbit an ellipse twice as long as it is wide; with e it departs;
//  - fig 2.5: on a circular orbit from any in-plane start, the 2:1 ellipse through that start;
//  - fig 2.8 (Molniya, starts on x): rho*min = rho01 whatever theta_0, rho*max periodic over
//    0..180 deg within 2 rho01 < rho*max < 5 rho01;
//  - fig 2.9 (Molniya, starts on y): both periodic, amplitudes growing with rho02, rho*max >= rho02;
//  - figs 2.10, 2.11: the GTO gives the same.
#include <algorithm>
#include <cmath>
#include <string>

#include <gtest/gtest.h>

#include "engine/scenario/inspection_scenario.h"
#include "tests/support/scenario_table.h"

namespace orbitlab::scenario {
namespace {

using In = InspectionScenarioInput;
using testing::NeverStop;
using testing::ScenarioTable;
using testing::summary_value;

In molniya() {
  In in;
  in.target.perigee_altitude_km = 497;
  in.target.eccentricity = 0.74;
  in.target.inclination_deg = 63.4;
  in.target.arg_perigee_deg = 270;
  return in;
}

In gto() {
  In in;
  in.target.perigee_altitude_km = 200;
  in.target.eccentricity = 0.73;
  in.target.inclination_deg = 51.6;
  return in;
}

ScenarioTable size_scan(In in, bool on_x) {
  auto& size_scan_mode = in.mode.emplace<In::SizeScan>();
  size_scan_mode.step_deg = 5;
  size_scan_mode.end_deg = 355;
  for (int k = 1; k <= 5; ++k) size_scan_mode.positions_m.insert(size_scan_mode.positions_m.end(), {on_x ? k * 1e3 : 0, on_x ? 0 : k * 1e3, 0});
  EXPECT_TRUE(validate_inspection_scenario(in, {}, {}).empty());
  ScenarioTable table;
  NeverStop control;
  run_inspection_scenario(in, {}, table, control);
  return table;
}

double min_of(const std::vector<double>& v) { return *std::min_element(v.begin(), v.end()); }
double max_of(const std::vector<double>& v) { return *std::max_element(v.begin(), v.end()); }

void expect_x_axis_pattern(const ScenarioTable& t, const char* orbit) {
  ASSERT_EQ(t.rows.size(), 72u);
  for (int k = 1; k <= 5; ++k) {
    const std::string l = "_x" + std::to_string(k) + "km";
    const double rho0 = k * 1e3;
    const std::vector<double> rmax = t.column("rho_max" + l), rmin = t.column("rho_min" + l);
    EXPECT_NEAR(min_of(rmin), rho0, 1e-3 * rho0) << orbit << l;  // the start is the nearest point
    EXPECT_NEAR(max_of(rmin), rho0, 1e-3 * rho0) << orbit << l;
    EXPECT_GT(min_of(rmax), 2 * rho0) << orbit << l;  // orbitlab: 2.32 (Molniya), 2.30 (GTO)
    EXPECT_LT(max_of(rmax), 5 * rho0) << orbit << l;  // orbitlab: 4.85, 4.70
    EXPECT_GT(max_of(rmax) / min_of(rmax), 1.8) << orbit << l;
    for (std::size_t j = 0; j < 36; ++j) {  // period 180 deg in theta_0
      EXPECT_NEAR(rmax[j + 36] / rmax[j], 1.0, 1e-3) << orbit << l << " theta0 " << t.abscissa[j];
    }
  }
}

void expect_y_axis_pattern(const ScenarioTable& t, const char* orbit) {
  ASSERT_EQ(t.rows.size(), 72u);
  double previous_amplitude = 0;
  for (int k = 1; k <= 5; ++k) {
    const std::string l = "_y" + std::to_string(k) + "km";
    const double rho0 = k * 1e3;
    const std::vector<double> rmax = t.column("rho_max" + l), rmin = t.column("rho_min" + l);
    EXPECT_GE(min_of(rmax), rho0 * (1 - 1e-6)) << orbit << l;
    EXPECT_GT(max_of(rmax) - min_of(rmax), 0.1 * rho0) << orbit << l;  // orbitlab: 0.17 rho02
    EXPECT_GT(max_of(rmin) - min_of(rmin), 0.05 * rho0) << orbit << l;  // orbitlab: 0.07 rho02
    const double amplitude = max_of(rmax) - min_of(rmax);
    EXPECT_GT(amplitude, previous_amplitude) << orbit << l;
    previous_amplitude = amplitude;
  }
}

TEST(S1Figs28To211, CharacteristicSizesAgainstTheta0OnMolniyaAndGto) {
  expect_x_axis_pattern(size_scan(molniya(), true), "Molniya");
  expect_y_axis_pattern(size_scan(molniya(), false), "Molniya");
  expect_x_axis_pattern(size_scan(gto(), true), "GTO");
  expect_y_axis_pattern(size_scan(gto(), false), "GTO");
}

TEST(S1Figs21And25, CircularOrbitsGiveTheTwoToOneEllipseAndEccentricityStretchesIt) {
  In in;
  auto& design_family = in.mode.emplace<In::DesignFamily>();
  in.target.perigee_altitude_km = 500;
  in.target.inclination_deg = 45;
  in.target.arg_perigee_deg = 10;
  in.target.arg_latitude_deg = 20;
  design_family.eccentricities = {0, 0.2, 0.4, 0.6};
  const JobTiming timing{22500, 30};
  ASSERT_TRUE(validate_inspection_scenario(in, timing, {}).empty());
  ScenarioTable table;
  NeverStop control;
  const RunOutcome fig21 = run_inspection_scenario(in, timing, table, control);
  EXPECT_NEAR(summary_value(fig21, "rho_max_e0"), 10000, 5);
  EXPECT_NEAR(summary_value(fig21, "rho_min_e0"), 5000, 1);
  double previous = 10000;
  for (const char* e : {"_e0.2", "_e0.4", "_e0.6"}) {  // orbitlab: 10252, 10724, 11654 m
    EXPECT_GT(summary_value(fig21, std::string("rho_max") + e), previous + 100) << e;
    previous = summary_value(fig21, std::string("rho_max") + e);
  }
  // Fig 2.5: (x0, y0) in-plane starts on the circular orbit: the ellipse's semi-minor axis b
  // (radial) and semi-major 2b through the start: x^2/b^2 + y^2/(4b^2) = 1.
  In fig25;
  fig25.mode.emplace<In::DesignFamily>().positions_m = {1000, 0, 0, 3000, 2000, 0, 5000, 4000, 0};
  const JobTiming period{5680, 20};
  ScenarioTable shapes;
  const RunOutcome out = run_inspection_scenario(fig25, period, shapes, control);
  for (const auto& [label, x0, y0] : {std::tuple{"_x1km", 1000.0, 0.0}, {"_x3km_y2km", 3000.0, 2000.0}, {"_x5km_y4km", 5000.0, 4000.0}}) {
    const double b = std::sqrt(x0 * x0 + y0 * y0 / 4);
    EXPECT_NEAR(summary_value(out, std::string("rho_min") + label), b, 0.01 * b) << label;
    EXPECT_NEAR(summary_value(out, std::string("rho_max") + label), 2 * b, 0.01 * b) << label;
    EXPECT_EQ(shapes.column(std::string("x") + label).size(), 285u);
  }
}

}  // namespace
}  // namespace orbitlab::scenario
