// Tests of engine/scenario/inspection/passive.cpp: passive flight and the theta scan.
#include <algorithm>

#include "engine/core/constants.h"
#include "engine/relative/inspection.h"
#include "tests/unit/engine/scenario/inspection/test_support.h"

namespace orbitlab::scenario {
namespace {

using namespace inspection_test;

// Passive flight at theta_0*_1 keeps (1.5) over 10 days; the samples carry the deformation.
TEST(InspectionScenario, PassiveFlightAtTheCriticalArgumentHolds) {
  In in;
  in.mode = In::Passive{};
  in.target.critical_argument = 1;
  Recorder rec;
  Control control;
  const RunOutcome out = run_inspection_scenario(in, {10 * 86400.0, 3600}, rec, control);
  ASSERT_EQ(out.status, RunStatus::kCompleted);
  EXPECT_EQ(rec.rows.size(), 241u);
  ASSERT_EQ(rec.columns[7].name, "deformation");
  ASSERT_EQ(rec.columns[8].name, "x_nominal");
  EXPECT_NEAR(summary(out, "theta0"), 47.5, 0.05);
  EXPECT_EQ(summary(out, "t_star_reached"), 0.0);
  // Still within (1.5) at the end: t* reads "> 10 days", the flag "no".
  const auto find = [&out](const std::string& name) {
    return *std::find_if(out.summary.begin(), out.summary.end(), [&name](const SummaryMetric& m) { return m.name == name; });
  };
  EXPECT_EQ(find("t_star").kind, SummaryMetric::Kind::kLowerBound);
  EXPECT_DOUBLE_EQ(find("t_star").value, 10.0);
  EXPECT_EQ(find("t_star_reached").kind, SummaryMetric::Kind::kFlag);
  EXPECT_EQ(find("rho_max").kind, SummaryMetric::Kind::kNumber);
  EXPECT_FALSE(find("deformation_measure").value_name.empty());
  EXPECT_LT(rec.rows.back()[7], 0.05);
  // The nominal (1.1) trajectory beside it stays on its 5 x 10 km ellipse.
  for (const auto& row : rec.rows) {
    const double d = std::hypot(row[8], row[9], row[10]);
    EXPECT_GT(d, 4999);
    EXPECT_LT(d, 10001);
  }
  EXPECT_DOUBLE_EQ(control.progress, 1.0);
}


// The scan: theta_0 is the abscissa, one row per theta_0, both Moon variants when asked; the
// cancel stops it.
TEST(InspectionScenario, ThetaScanSamplesByThetaAndCancels) {
  In in;
  auto& theta_scan = in.mode.emplace<In::ThetaScan>();
  theta_scan.start_deg = 40;
  theta_scan.end_deg = 50;
  theta_scan.step_deg = 7.5;
  theta_scan.with_and_without_moon = true;
  const JobTiming timing{2 * 86400.0, 0};
  ASSERT_TRUE(validate_inspection_scenario(in, timing, {}).empty());
  Recorder rec;
  Control control;
  const RunOutcome out = run_inspection_scenario(in, timing, rec, control);
  ASSERT_EQ(rec.abscissa->name, "theta0");
  EXPECT_EQ(rec.t, (std::vector<double>{40, 47.5}));
  ASSERT_EQ(rec.columns.size(), 4u);
  EXPECT_EQ(rec.rows[1][1], 0.0);    // at 47.5 deg (1.5) holds for the 2 days of the cap
  EXPECT_EQ(rec.rows[1][0], 2.0);    // t* reported as the cap
  EXPECT_EQ(summary(out, "best_theta0"), 47.5);

  Control stop;
  stop.stop_after = 3;
  EXPECT_EQ(run_inspection_scenario(in, timing, rec, stop).status, RunStatus::kCancelled);
}


}  // namespace
}  // namespace orbitlab::scenario
