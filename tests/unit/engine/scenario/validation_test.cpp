#include "engine/scenario/validation.h"

#include <cmath>

#include <gtest/gtest.h>

#include "engine/scenario/attitude_analysis.h"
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

TEST(Validation, HelpersForOptionalsAnglesVectorsInertiaAndEpochs) {
  std::vector<FieldError> errors;
  require_in(errors, "unset", std::optional<double>{}, ranges::kOrbitRate_rad_s, "rad/s");  // the default applies
  require_in(errors, "rate", std::optional<double>{0.02}, ranges::kOrbitRate_rad_s, "rad/s");
  require_angle(errors, "theta", 721, 720);
  require_angle(errors, "raan", NAN);
  require_angle(errors, "fine", -719.5, 720);
  require_vector3(errors, "short", {1, 2});
  require_vector3(errors, "empty", {});
  require_rigid_body_inertia(errors, "flat", {1, 1, 3});
  require_epoch_utc(errors, "old", "1960-01-01T00:00:00Z");
  require_epoch_utc(errors, "junk", "yesterday");
  require_epoch_utc(errors, "default", "");
  std::vector<std::string> paths;
  for (const auto& e : errors) paths.push_back(e.path + ": " + e.message);
  ASSERT_EQ(paths.size(), 7u) << ::testing::PrintToString(paths);
  EXPECT_EQ(paths[0], "rate: must be in (0, 0.01) rad/s");
  EXPECT_EQ(paths[1], "theta: must be a finite angle within +-720 deg");
  EXPECT_EQ(paths[2], "raan: must be a finite angle in degrees");
  EXPECT_EQ(paths[3], "short: must list 3 finite values (axes 1, 2, 3)");
  EXPECT_EQ(paths[4], "flat: must be positive and satisfy the triangle inequalities of a rigid body");
  EXPECT_EQ(paths[5], "old: must lie between 1972 (UTC leap seconds) and 2199");
  EXPECT_EQ(paths[6].rfind("junk: ", 0), 0u);
}

// One law enum for the engine: the analysis takes attitude::ControlLaw, and only the laws that
// sections 5 and 6 analyse.
TEST(Validation, AttitudeAnalysisNamesTheLawsItAnalyses) {
  AttitudeAnalysisInput in;
  EXPECT_EQ(validate_attitude_analysis(in).at(0).message, "required: LAW_17 or LAW_19");
  in.law = attitude::ControlLaw::kLaw15;
  EXPECT_EQ(validate_attitude_analysis(in).at(0).message, "sections 5 and 6 analyse LAW_17 and LAW_19 only");
  in.law = attitude::ControlLaw::kLaw19;
  EXPECT_TRUE(validate_attitude_analysis(in).empty());
}

// Every eccentricity field of the inspection kind shares one range.
TEST(Validation, OneEccentricityRangeForTargetFamilyAndTable) {
  using In = InspectionScenarioInput;
  In family;
  family.target.eccentricity = 0.95;
  family.mode.emplace<In::DesignFamily>().eccentricities = {0.95};
  In table;
  table.mode = In::DesignTable{{1000}, {500}, {0.95, 0.99}};  // x0, altitudes, eccentricities
  std::vector<std::string> messages;
  for (const auto& e : validate_inspection_scenario(family, {600, 60}, {})) messages.push_back(e.path + ": " + e.message);
  for (const auto& e : validate_inspection_scenario(table, {0, 0}, {})) messages.push_back(e.path + ": " + e.message);
  EXPECT_EQ(messages, (std::vector<std::string>{"inspection.target.eccentricity: must be in [0, 0.95)",
                                                "inspection.design_family.eccentricities: values must be in [0, 0.95)",
                                                "inspection.design_table.eccentricities: values must be in [0, 0.95)"}));
}

}  // namespace
}  // namespace orbitlab::scenario
