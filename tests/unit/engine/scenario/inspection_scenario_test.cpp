// The checks every inspection mode shares (target, start, integration settings): a bad field
// is named by its path. Each mode's own tests are in inspection/<mode>_test.cpp.
#include "engine/scenario/inspection_scenario.h"
#include "tests/unit/engine/scenario/inspection/test_support.h"

namespace orbitlab::scenario {
namespace {

using namespace inspection_test;

TEST(InspectionScenario, BadInputNamesTheField) {
  In in;
  in.mode = In::ThetaScan{};
  in.target.inclination_deg = 20;
  in.target.critical_argument = 2;
  in.start.velocity = In::Start::Velocity::kGiven;
  in.start.position_m = {1, 2};
  const auto errors = validate_inspection_scenario(in, {86400, 60}, {});
  const auto has = [&](const std::string& path) { return Contains(Field(&FieldError::path, path)); };
  EXPECT_THAT(errors, has("inspection.target.critical_argument"));  // no theta_0* at i = 20 deg
  EXPECT_THAT(errors, has("inspection.start.velocity_m_s"));
  EXPECT_THAT(errors, has("inspection.start.position_m"));
  EXPECT_THAT(errors, has("sample_interval_s"));  // a scan samples theta_0
  In table;
  table.mode = In::DesignTable{};
  EXPECT_THAT(validate_inspection_scenario(table, {}, {}), has("inspection.design_table.x0_m"));
}

// The dense-output integrators apply to passive flights (and their corrections) only; their
// settings only with them.
TEST(InspectionScenario, FlightIntegratorSettingsAreChecked) {
  const auto has = [&](const std::string& path) { return Contains(Field(&FieldError::path, path)); };
  In passive;
  passive.flight.integrator = In::Flight::Integrator::kAdams8;
  EXPECT_TRUE(validate_inspection_scenario(passive, {86400, 600}, {}).empty());
  passive.flight.rel_tolerance = 1e-12;  // RKF78's
  passive.flight.monitor_interval_s = 0;
  EXPECT_THAT(validate_inspection_scenario(passive, {86400, 600}, {}),
              AllOf(has("inspection.flight.rel_tolerance"), has("inspection.flight.monitor_interval_s")));
  passive.flight.integrator = In::Flight::Integrator::kRkf78;
  passive.flight.rel_tolerance = 1e-3;
  passive.flight.monitor_interval_s = 30;
  EXPECT_THAT(validate_inspection_scenario(passive, {86400, 600}, {}), has("inspection.flight.rel_tolerance"));
  In rk4;
  rk4.flight.monitor_interval_s = 30;
  EXPECT_THAT(validate_inspection_scenario(rk4, {86400, 600}, {}), has("inspection.flight.monitor_interval_s"));
  In maintenance;  // the corrections fly the dense paths too
  maintenance.mode = In::ImpulseMaintenance{};
  maintenance.flight.integrator = In::Flight::Integrator::kAdams8;
  EXPECT_TRUE(validate_inspection_scenario(maintenance, {86400, 600}, {}).empty());
  In control;
  control.mode = In::ContinuousControl{};
  control.flight.integrator = In::Flight::Integrator::kAdams8;
  EXPECT_THAT(validate_inspection_scenario(control, {}, {}), has("inspection.flight.integrator"));
}

// SDRE's adaptive Riccati takes a tolerance in [1e-12, 1e-6].
TEST(InspectionScenario, RiccatiToleranceIsChecked) {
  In in;
  auto& campaign = in.mode.emplace<In::ContinuousControl>();
  In::ControlCase c;
  c.control.law = relative::ControlLaw::kSdre;
  c.control.riccati_rel_tolerance = 1e-10;
  campaign.cases = {c};
  EXPECT_TRUE(validate_inspection_scenario(in, {0, 600}, {}).empty());
  std::get<In::ContinuousControl>(in.mode).cases[0].control.riccati_rel_tolerance = 1e-3;
  EXPECT_THAT(validate_inspection_scenario(in, {0, 600}, {}),
              Contains(Field(&FieldError::path, "inspection.continuous_control.control.riccati_rel_tolerance")));
}

TEST(InspectionScenario, ControlFlightToleranceIsChecked) {
  In in;
  auto& campaign = in.mode.emplace<In::ContinuousControl>();
  In::ControlCase c;
  c.control.flight_rel_tolerance = 1e-12;
  campaign.cases = {c};
  EXPECT_TRUE(validate_inspection_scenario(in, {0, 600}, {}).empty());
  const std::string path = "inspection.continuous_control.control.flight_rel_tolerance";
  std::get<In::ContinuousControl>(in.mode).cases[0].control.flight_rel_tolerance = 1e-6;
  EXPECT_THAT(validate_inspection_scenario(in, {0, 600}, {}), Contains(Field(&FieldError::path, path)));
  std::get<In::ContinuousControl>(in.mode).cases[0].control.flight_rel_tolerance = 1e-12;
  std::get<In::ContinuousControl>(in.mode).cases[0].control.continuous_feedback = true;
  EXPECT_THAT(validate_inspection_scenario(in, {0, 600}, {}), Contains(Field(&FieldError::path, path)));
}

}  // namespace
}  // namespace orbitlab::scenario
