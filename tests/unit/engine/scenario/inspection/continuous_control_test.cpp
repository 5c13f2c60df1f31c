// Tests of engine/scenario/inspection/continuous_control.cpp: chapter 4's cases.
#include "engine/core/constants.h"
#include "engine/relative/inspection.h"
#include "tests/unit/engine/scenario/inspection/test_support.h"

namespace orbitlab::scenario {
namespace {

using namespace inspection_test;

// Chapter 4: cases side by side on one time axis (a shorter horizon leaves gaps), the tables'
// metrics per case in the summary, and the inputs checked per case.
TEST(InspectionScenario, ContinuousControlCasesShareTheTimeAxis) {
  In in;
  auto& campaign = in.mode.emplace<In::ContinuousControl>();
  in.target.perigee_altitude_km = 400;
  In::ControlCase lqr, sdre;
  lqr.label = "lqr";
  lqr.control.density_kg_m3 = 6e-12;
  lqr.control.resolve_count = 5;
  lqr.control.horizon_s = 2000;
  sdre = lqr;
  sdre.label = "sdre";
  sdre.control.law = relative::ControlLaw::kSdre;
  sdre.control.horizon_s = 1000;
  sdre.x0_m = 2000;
  campaign.cases = {lqr, sdre};
  const JobTiming timing{0, 100};
  ASSERT_TRUE(validate_inspection_scenario(in, timing, {}).empty());
  Recorder rec;
  Control control;
  const RunOutcome out = run_inspection_scenario(in, timing, rec, control);
  ASSERT_EQ(rec.columns.size(), 24u);
  EXPECT_EQ(rec.columns[0].name, "x_lqr");
  EXPECT_EQ(rec.columns[12].name, "x_sdre");
  EXPECT_EQ(rec.columns[22].name, "u_x_sdre");
  EXPECT_EQ(rec.t.size(), 21u);  // 0..2000 s every 100 s: the longest horizon
  EXPECT_EQ(rec.rows[0][0], 5000.0);
  EXPECT_EQ(rec.rows[0][12], 2000.0);
  EXPECT_TRUE(std::isnan(rec.rows[15][12]));  // after the SDRE case's 1000 s
  EXPECT_FALSE(std::isnan(rec.rows[10][12]));
  EXPECT_EQ(summary(out, "resolves_lqr"), 5);
  EXPECT_DOUBLE_EQ(summary(out, "resolve_interval_sdre"), 200);
  EXPECT_GT(summary(out, "drag_accel_lqr"), 0);  // Δσ > 0: the inspector drifts ahead
  EXPECT_GT(summary(out, "delta_v_lqr"), 0);
  EXPECT_NEAR(summary(out, "energy_difference_proxy_lqr"), 2 * relative::kS1EarthMu_m3_s2 / std::pow(6771e3, 2) * summary(out, "dx_final_lqr"), 1e-9);

  const auto has = [](const std::string& path) { return Contains(Field(&FieldError::path, path)); };
  campaign.cases[1].label = "lqr";
  campaign.cases[0].control.thruster = "warp";
  in.target.eccentricity = 0.1;
  const auto errors = validate_inspection_scenario(in, timing, {});
  EXPECT_THAT(errors, AllOf(has("inspection.continuous_control.cases[1].label"), has("inspection.continuous_control.cases[0].control.thruster"),
                            has("inspection.target.eccentricity")));
  In::ControlCase unnamed;
  campaign.cases = {unnamed, unnamed};
  EXPECT_THAT(validate_inspection_scenario(in, {0, 0}, {}), AllOf(has("inspection.continuous_control.cases[0].label"), has("sample_interval_s")));
}


// Tables 4.10/4.11's navigation errors by where they enter: an error in the start alone, with the
// nominal begun at the flown start, only moves the nominal (each flight's ΔE within 2 % of the
// case's own, the drag's effect); with the nominal from the designed start, or with errors in the
// estimates, the law answers them (ΔE and ΔV change). An on/off thrust model needs a limit.
TEST(InspectionScenario, NavigationErrorsEnterWhereTheSpecSays) {
  In in;
  auto& campaign = in.mode.emplace<In::ContinuousControl>();
  in.target.perigee_altitude_km = 400;
  in.seed = 3;
  In::ControlCase c;
  c.control.density_kg_m3 = 6e-12;
  c.control.terminal_weight = 1e-4;
  c.control.velocity_weight = 1e4;
  c.control.resolve_count = 5;
  c.control.navigation_runs = 20;
  using Errors = In::Control::NavigationErrors;
  const auto run = [&](Errors where, bool from_design) {
    In::ControlCase k = c;
    k.control.navigation_errors = where;
    k.control.nominal_from_design = from_design;
    campaign.cases = {k};
    EXPECT_TRUE(validate_inspection_scenario(in, {0, 600}, {}).empty());
    Recorder rec;
    Control control;
    return run_inspection_scenario(in, {0, 600}, rec, control);
  };
  const RunOutcome start_only = run(Errors::kStartOnly, false);
  const double own = summary(start_only, "energy_difference_proxy");
  EXPECT_NEAR(summary(start_only, "energy_difference_proxy_mean") / own, 1, 0.02);
  EXPECT_NEAR(summary(start_only, "delta_v_mean") / summary(start_only, "delta_v"), 1, 0.02);
  const RunOutcome designed = run(Errors::kStartOnly, true);
  EXPECT_GT(summary(designed, "delta_v_mean"), 1.5 * summary(designed, "delta_v"));
  const RunOutcome estimates = run(Errors::kEstimatesOnly, false);
  EXPECT_GT(summary(estimates, "delta_v_mean"), 1.5 * summary(estimates, "delta_v"));
  const RunOutcome both = run(Errors::kStartAndEstimates, false);
  EXPECT_NE(summary(both, "delta_v_mean"), summary(estimates, "delta_v_mean"));

  c.control.navigation_runs = 0;
  c.control.thrust_model = relative::ThrustModel::kOnOff;
  campaign.cases = {c};
  EXPECT_THAT(validate_inspection_scenario(in, {0, 600}, {}),
              Contains(Field(&FieldError::path, "inspection.continuous_control.control.thrust_model")));
  campaign.cases[0].control.thruster = "CHT";
  EXPECT_TRUE(validate_inspection_scenario(in, {0, 600}, {}).empty());
}

}  // namespace
}  // namespace orbitlab::scenario
