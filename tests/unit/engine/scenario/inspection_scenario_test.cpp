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

}  // namespace
}  // namespace orbitlab::scenario
