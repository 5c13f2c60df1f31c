// Tests of engine/scenario/inspection/impulse_maintenance.cpp: chapter 3's cases.
#include <algorithm>

#include "engine/core/constants.h"
#include "engine/relative/inspection.h"
#include "tests/unit/engine/scenario/inspection/test_support.h"

namespace orbitlab::scenario {
namespace {

using namespace inspection_test;

// Chapter 3: cases on one time axis with the ΔV used so far, the impulses in the summary.
TEST(InspectionScenario, ImpulseMaintenanceCasesShareTheTimeAxis) {
  In in;
  auto& campaign = in.mode.emplace<In::ImpulseMaintenance>();
  In::MaintenanceCase best, fixed;
  best.label = "best";
  best.maintenance.max_impulses = 2;
  fixed = best;
  fixed.label = "fixed";
  fixed.maintenance.point = 2;
  fixed.maintenance.max_impulses = 1;
  campaign.cases = {best, fixed};
  const JobTiming timing{3 * 86400.0, 600};
  ASSERT_TRUE(validate_inspection_scenario(in, timing, {}).empty());
  Recorder rec;
  Control control;
  const RunOutcome out = run_inspection_scenario(in, timing, rec, control);
  ASSERT_EQ(rec.columns.size(), 12u);
  EXPECT_EQ(rec.columns[5].name, "delta_v_used_best");
  EXPECT_EQ(summary(out, "impulses_best"), 2);
  EXPECT_EQ(summary(out, "impulses_fixed"), 1);
  const auto impulse = std::find_if(out.summary.begin(), out.summary.end(),
                                    [](const SummaryMetric& m) { return m.name == "impulse2_delta_v_best"; });
  ASSERT_NE(impulse, out.summary.end());
  EXPECT_EQ(impulse->series, "impulse_delta_v");
  EXPECT_EQ(impulse->index, 2);
  EXPECT_EQ(impulse->group, "best");
  EXPECT_NEAR(summary(out, "impulse1_theta_fixed"), 180 - std::asin(1 / (std::sqrt(3.0) * std::sin(51.6 * constants::kDegToRad))) * constants::kRadToDeg, 1e-5);
  // The ΔV used steps up by each impulse and ends at the total.
  double last = 0;
  for (const auto& row : rec.rows) {
    if (std::isnan(row[5])) break;
    EXPECT_GE(row[5], last);
    last = row[5];
  }
  EXPECT_NEAR(last, summary(out, "delta_v_total_best"), 1e-12);
  EXPECT_GT(summary(out, "t_star_initial_best"), 0);

  const auto has = [](const std::string& path) { return Contains(Field(&FieldError::path, path)); };
  campaign.cases[1].maintenance.point = 5;
  campaign.cases[0].maintenance.fixed_magnitude_m_s = -1;
  in.target.inclination_deg = 20;
  EXPECT_THAT(validate_inspection_scenario(in, timing, {}),
              AllOf(has("inspection.impulse_maintenance.cases[1].maintenance.point"), has("inspection.impulse_maintenance.cases[0].maintenance.fixed_magnitude_m_s"),
                    has("inspection.target.inclination_deg")));
}


}  // namespace
}  // namespace orbitlab::scenario
