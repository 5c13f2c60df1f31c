#include "engine/scenario/validation.h"

#include <cmath>

#include <gtest/gtest.h>

#include "engine/scenario/inspection_scenario.h"

namespace orbitlab::scenario {
namespace {

TEST(Validation, IntervalsSayTheirBoundsAndRejectNaN) {
  EXPECT_EQ(ranges::kEccentricity.text(), "[0, 0.95)");
  EXPECT_TRUE(ranges::kEccentricity.contains(0));
  EXPECT_FALSE(ranges::kEccentricity.contains(0.95));
  EXPECT_FALSE(ranges::kEccentricity.contains(NAN));
  EXPECT_EQ((Interval{0, 600, true, false}.text()), "(0, 600]");
  std::vector<FieldError> errors;
  require_in(errors, "a.b", 200000, ranges::kPerigeeAltitude_km, "km");
  require_each_in(errors, "a.list", {0.1, 2, 3}, ranges::kEccentricity);
  require(errors, "a.c", true, "never");
  ASSERT_EQ(errors.size(), 2u);
  EXPECT_EQ(errors[0].message, "must be in [100, 100000] km");
  EXPECT_EQ(errors[1].path, "a.list");
  EXPECT_EQ(errors[1].message, "values must be in [0, 0.95)");  // once, however many are out
}

// Every eccentricity field of the inspection kind shares one range.
TEST(Validation, OneEccentricityRangeForTargetFamilyAndTable) {
  InspectionScenarioInput family;
  family.mode = InspectionScenarioInput::Mode::kDesignFamily;
  family.eccentricity = 0.95;
  family.family_eccentricities = {0.95};
  InspectionScenarioInput table;
  table.mode = InspectionScenarioInput::Mode::kDesignTable;
  table.table_x0_m = {1000};
  table.table_perigee_altitudes_km = {500};
  table.table_eccentricities = {0.95, 0.99};
  std::vector<std::string> messages;
  for (const auto& e : validate_inspection_scenario(family, {600, 60}, {})) messages.push_back(e.path + ": " + e.message);
  for (const auto& e : validate_inspection_scenario(table, {0, 0}, {})) messages.push_back(e.path + ": " + e.message);
  EXPECT_EQ(messages, (std::vector<std::string>{"inspection.target.eccentricity: must be in [0, 0.95)",
                                                "inspection.family_eccentricities: values must be in [0, 0.95)",
                                                "inspection.table_eccentricities: values must be in [0, 0.95)"}));
}

}  // namespace
}  // namespace orbitlab::scenario
