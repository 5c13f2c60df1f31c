// Seed 001 section 2.3.1, figs 2.12 and 2.13: on circular orbits of 300-1000 km (i = 51.6 deg) a
// 3U inspector about a 6U target is disturbed by differential drag (Δσ = 3e-3 m^2/kg), J2 and the
// Moon, each taken alone. The thesis's findings (its figures are not printed as numbers):
//  - drag dominates at low altitudes, J2 at high ones, since the density falls;
//  - J2's influence changes little with altitude;
//  - the Moon hardly matters on these orbits (it matters on HEO, figs 2.15/2.16).
// orbitlab's density is the static exponential atmosphere (the thesis does not print its own), so
// the crossover altitude is orbitlab's, not the thesis's; what is checked are the three findings.
#include <string>

#include <gtest/gtest.h>

#include "engine/scenario/inspection_scenario.h"
#include "tests/support/scenario_table.h"

namespace orbitlab::scenario {
namespace {

using In = InspectionScenarioInput;

using testing::NeverStop;
using testing::ScenarioTable;

TEST(S1Figs212And213, DragDominatesLowJ2HighAndTheMoonHardlyMatters) {
  In in;
  auto& perturbation_sweep = in.mode.emplace<In::PerturbationSweep>();
  in.start.position_m = {500, 0, 0};  // the thesis's a = 1 km ellipse
  in.flight.step_s = 20;                       // t* moves by < 3e-5 (relative) against 10 s
  perturbation_sweep.altitudes_km = {300, 500, 700, 1000};
  perturbation_sweep.x0_m = {500, 5000};
  perturbation_sweep.ballistic_differences_m2_kg = {0.003};
  const JobTiming timing{70 * 86400.0, 0};
  ScenarioTable table;
  NeverStop control;
  const RunOutcome out = run_inspection_scenario(in, timing, table, control);
  ASSERT_EQ(table.rows.size(), 4u);
  const std::size_t low = 0, high = 3;

  // Drag against J2, in t* and in the differential acceleration, at both ends of the range.
  EXPECT_LT(table.at(low, "t_star_drag_dsigma0.003"), 0.5 * table.at(low, "t_star_j2_a1km"));
  EXPECT_GT(table.at(high, "t_star_drag_dsigma0.003"), 5 * table.at(high, "t_star_j2_a1km"));
  EXPECT_GT(table.at(low, "accel_drag_dsigma0.003"), 0.5 * table.at(low, "accel_j2_a1km"));
  EXPECT_LT(table.at(high, "accel_drag_dsigma0.003"), 1e-3 * table.at(high, "accel_j2_a1km"));
  for (std::size_t k = 1; k < table.rows.size(); ++k) {  // t*_drag grows with altitude
    EXPECT_GT(table.at(k, "t_star_drag_dsigma0.003"), 1.5 * table.at(k - 1, "t_star_drag_dsigma0.003"));
  }
  const double crossover = testing::summary_value(out, "drag_j2_crossover_dsigma0.003");
  EXPECT_GT(crossover, 400);  // orbitlab (exponential atmosphere): 532 km
  EXPECT_LT(crossover, 700);

  // J2 changes little with altitude: its t* within 40 % and its acceleration within a factor 2
  // over 300-1000 km (orbitlab: 0.23 -> 0.32 days; 4.4e-6 -> 2.7e-6 m/s^2 for a = 1 km), and the
  // acceleration is proportional to the size.
  for (const char* size : {"_a1km", "_a10km"}) {
    const std::string t = std::string("t_star_j2") + size, a = std::string("accel_j2") + size;
    EXPECT_LT(table.at(high, t) / table.at(low, t), 1.4) << size;
    EXPECT_GT(table.at(high, t) / table.at(low, t), 1.0) << size;
    EXPECT_LT(table.at(low, a) / table.at(high, a), 2.0) << size;
  }
  EXPECT_NEAR(table.at(low, "accel_j2_a10km") / table.at(low, "accel_j2_a1km"), 10, 0.05);

  // The Moon: four orders below J2 and (1.5) holds for the whole 70 days at every altitude.
  for (std::size_t k = 0; k < table.rows.size(); ++k) {
    EXPECT_LT(table.at(k, "accel_moon"), 1e-4 * table.at(k, "accel_j2_a1km"));
    EXPECT_EQ(table.at(k, "t_star_moon"), 70.0);
  }
}

}  // namespace
}  // namespace orbitlab::scenario
