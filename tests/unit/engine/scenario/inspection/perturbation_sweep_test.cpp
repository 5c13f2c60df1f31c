// Tests of engine/scenario/inspection/perturbation_sweep.cpp: each disturbance alone against the altitude.
#include "engine/core/constants.h"
#include "engine/relative/inspection.h"
#include "tests/unit/engine/scenario/inspection/test_support.h"

namespace orbitlab::scenario {
namespace {

using namespace inspection_test;

// Figs 2.12-2.13: one row per altitude; the columns name each disturbance and its size; a given
// density is used as given (drag scales with it), and the inputs are checked.
TEST(InspectionScenario, PerturbationSweepGivesAccelerationsAndTStarPerAltitude) {
  In in;
  auto& perturbation_sweep_mode = in.mode.emplace<In::PerturbationSweep>();
  in.start.position_m = {500, 0, 0};
  in.flight.step_s = 20;
  perturbation_sweep_mode.altitudes_km = {300, 900};
  perturbation_sweep_mode.x0_m = {500};
  perturbation_sweep_mode.ballistic_differences_m2_kg = {0.003};
  const JobTiming timing{2 * 86400.0, 0};
  ASSERT_TRUE(validate_inspection_scenario(in, timing, {}).empty());
  Recorder rec;
  Control control;
  const RunOutcome out = run_inspection_scenario(in, timing, rec, control);
  EXPECT_EQ(rec.abscissa->name, "altitude");
  std::vector<std::string> names;
  for (const auto& c : rec.columns) names.push_back(c.name);
  EXPECT_EQ(names, (std::vector<std::string>{"density", "accel_j2_a1km", "accel_moon", "accel_drag_dsigma0.003",
                                             "t_star_j2_a1km", "t_star_moon", "t_star_drag_dsigma0.003"}));
  EXPECT_EQ(rec.t, (std::vector<double>{300, 900}));
  EXPECT_DOUBLE_EQ(rec.rows[0][0], 2.418e-11);  // Vallado's 300 km base density
  EXPECT_DOUBLE_EQ(rec.rows[1][5], 2.0);        // the Moon keeps (1.5) to the 2-day cap
  EXPECT_GT(summary(out, "drag_j2_crossover_dsigma0.003"), 300);
  EXPECT_LT(summary(out, "drag_j2_crossover_dsigma0.003"), 900);

  perturbation_sweep_mode.drag_density_kg_m3 = {2 * 2.418e-11, 0};
  Recorder given;
  run_inspection_scenario(in, timing, given, control);
  EXPECT_NEAR(given.rows[0][3] / rec.rows[0][3], 2.0, 1e-12);
  EXPECT_EQ(given.rows[1][3], 0.0);
  EXPECT_EQ(given.rows[1][6], 2.0);  // no drag: the cap

  const auto has = [](const std::string& path) { return Contains(Field(&FieldError::path, path)); };
  perturbation_sweep_mode.drag_density_kg_m3 = {1e-12};
  perturbation_sweep_mode.altitudes_km = {900, 300};
  perturbation_sweep_mode.ballistic_differences_m2_kg = {-1};
  const auto errors = validate_inspection_scenario(in, {86400, 60}, {});
  EXPECT_THAT(errors, has("inspection.perturbation_sweep.drag_density_kg_m3"));
  EXPECT_THAT(errors, has("inspection.perturbation_sweep.altitudes_km"));
  EXPECT_THAT(errors, has("inspection.perturbation_sweep.ballistic_differences_m2_kg"));
  EXPECT_THAT(errors, has("sample_interval_s"));
}


}  // namespace
}  // namespace orbitlab::scenario
