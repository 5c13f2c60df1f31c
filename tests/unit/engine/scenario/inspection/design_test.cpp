// Tests of engine/scenario/inspection/design.cpp: the nominal trajectory, families, size scans and design tables.
#include "engine/core/constants.h"
#include "engine/relative/inspection.h"
#include "tests/unit/engine/scenario/inspection/test_support.h"

namespace orbitlab::scenario {
namespace {

using namespace inspection_test;

// The design table: one row per x0 (the abscissa), three columns per (altitude, e) block, the
// same numbers as the engine's (2.8) and (2.9).
TEST(InspectionScenario, DesignTableRowsAreTheEngineFormulas) {
  In in;
  auto& design_table = in.mode.emplace<In::DesignTable>();
  design_table.x0_m = {250, 5000};
  design_table.perigee_altitudes_km = {500, 1000};
  design_table.eccentricities = {0, 0.02};
  ASSERT_TRUE(validate_inspection_scenario(in, {}, {}).empty());
  Recorder rec;
  Control control;
  run_inspection_scenario(in, {}, rec, control);
  ASSERT_TRUE(rec.abscissa.has_value());
  EXPECT_EQ(rec.abscissa->name, "x0");
  EXPECT_EQ(rec.t, (std::vector<double>{250, 5000}));
  ASSERT_EQ(rec.columns.size(), 12u);
  EXPECT_EQ(rec.columns[3].name, "y_dot0_h1000km_e0");
  EXPECT_EQ(rec.columns[6].name, "y_dot0_h500km_e0.02");
  relative::TargetOrbit o;
  o.perigee_altitude_m = 1000e3;
  const relative::TargetPolar p = relative::target_polar(o, relative::kS1EarthMu_m3_s2);
  const Eigen::Vector3d rho(5000, 0, 0);
  EXPECT_DOUBLE_EQ(rec.rows[1][3], relative::energy_matched_velocity(p, rho, 0, relative::kS1EarthMu_m3_s2).y());
  EXPECT_DOUBLE_EQ(rec.rows[1][4], relative::hill_velocity(p, rho).y());
  EXPECT_DOUBLE_EQ(rec.rows[1][5], std::abs(rec.rows[1][3] - rec.rows[1][4]));
}


// Design: a closed trajectory over one period, its sizes and equal energies in the summary.
TEST(InspectionScenario, DesignGivesAClosedTrajectoryAndItsSizes) {
  In in;
  in.mode = In::Design{};
  in.target.perigee_altitude_km = 500;
  in.flight.step_s = 1;
  Recorder rec;
  Control control;
  const double period = 2 * constants::kPi * std::sqrt(std::pow(6871e3, 3) / relative::kS1EarthMu_m3_s2);
  const RunOutcome out = run_inspection_scenario(in, {period, 60}, rec, control);
  EXPECT_FALSE(rec.abscissa.has_value());
  EXPECT_EQ(rec.columns.front().name, "x");
  EXPECT_LT(summary(out, "closure_after_one_period"), 0.05);
  EXPECT_NEAR(summary(out, "rho_max"), 10000, 5);
  EXPECT_NEAR(summary(out, "rho_min"), 5000, 1);
  EXPECT_NEAR(summary(out, "inspector_energy"), summary(out, "target_energy"), 1e-6);
  EXPECT_NEAR(summary(out, "y_dot0"), -11.0831, 1e-4);
  EXPECT_NEAR(rec.rows.back()[0], 5000, 0.05);  // back at x0 after the period
}


// Figs 2.1-2.11: a family names its members by what its lists vary; a size scan has one
// rho_max/rho_min pair per start; several starts need designed velocities.
TEST(InspectionScenario, DesignFamilyAndSizeScanNameTheirMembers) {
  In family;
  auto& design_family = family.mode.emplace<In::DesignFamily>();
  design_family.positions_m = {1000, 0, 0, 0, 2000, 0};
  design_family.eccentricities = {0, 0.1};
  const JobTiming timing{600, 60};
  ASSERT_TRUE(validate_inspection_scenario(family, timing, {}).empty());
  Recorder rec;
  Control control;
  const RunOutcome out = run_inspection_scenario(family, timing, rec, control);
  ASSERT_EQ(rec.columns.size(), 12u);
  EXPECT_EQ(rec.columns[0].name, "x_e0_x1km");
  EXPECT_EQ(rec.columns[4].name, "y_e0_y2km");
  EXPECT_EQ(rec.columns[9].name, "x_e0.1_y2km");
  EXPECT_EQ(rec.rows.front()[0], 1000.0);  // t = 0: the start itself
  EXPECT_NEAR(summary(out, "rho_min_e0_x1km"), 1000, 1);
  EXPECT_EQ(rec.t.size(), 11u);

  In scan;
  auto& size_scan = scan.mode.emplace<In::SizeScan>();
  size_scan.positions_m = {1000, 0, 0};
  size_scan.step_deg = 90;
  size_scan.end_deg = 270;
  ASSERT_TRUE(validate_inspection_scenario(scan, {}, {}).empty());
  Recorder sizes;
  run_inspection_scenario(scan, {}, sizes, control);
  EXPECT_EQ(sizes.abscissa->name, "theta0");
  EXPECT_EQ(sizes.t, (std::vector<double>{0, 90, 180, 270}));
  EXPECT_NEAR(sizes.rows[0][0], 2000, 2);  // rho_max_x1km, circular: the 2:1 ellipse
  EXPECT_NEAR(sizes.rows[0][1], 1000, 1);

  const auto has = [](const std::string& path) { return Contains(Field(&FieldError::path, path)); };
  size_scan.positions_m = {1000, 0};
  EXPECT_THAT(validate_inspection_scenario(scan, timing, {}), AllOf(has("inspection.size_scan.positions_m"), has("duration_s")));
  family.start.velocity = In::Start::Velocity::kGiven;
  family.start.velocity_m_s = {0, 1, 0};
  design_family.positions_m = {0, 0, 0};
  EXPECT_THAT(validate_inspection_scenario(family, timing, {}), AllOf(has("inspection.start.velocity"), has("inspection.design_family.positions_m")));
}


}  // namespace
}  // namespace orbitlab::scenario
