#include "server/presets.h"

#include <gtest/gtest.h>

#include "server/jobs/scenario_runner.h"

namespace orbitlab::server {
namespace {

// Every compiled-in preset parses, names itself after its file, has a description, and passes
// the same validation a submission does.
TEST(Presets, BuiltInPresetsAreValidJobs) {
  const PresetCatalog catalog = PresetCatalog::built_in();
  ASSERT_TRUE(catalog.find("orbit-leo-j2-1day").has_value());
  for (const auto& preset : catalog.all()) {
    EXPECT_FALSE(preset.description().empty()) << preset.name();
    EXPECT_EQ(describe_errors(validate_spec(preset.spec(), scenario::JobLimits{})), "")
        << preset.name();
  }
}

// The seed-000 orbit preset carries the numbers of S0 section 1.
TEST(Presets, LeoPresetIsTheSeed000Orbit) {
  const auto preset = PresetCatalog::built_in().find("orbit-leo-j2-1day");
  ASSERT_TRUE(preset.has_value());
  const auto& o = preset->spec().orbit();
  EXPECT_EQ(o.perigee_altitude_km(), 400);
  EXPECT_EQ(o.apogee_altitude_km(), 450);
  EXPECT_EQ(o.inclination_deg(), 63);
  EXPECT_EQ(o.raan_deg(), 164);
  EXPECT_EQ(o.arg_perigee_deg(), 53.5);
  EXPECT_EQ(o.initial_arg_latitude_deg(), 0);
  EXPECT_EQ(preset->spec().duration_s(), 86400);
}

TEST(Presets, MisnamedOrInvalidPresetIsRefused) {
  using Sources = std::vector<std::pair<std::string, std::string>>;
  EXPECT_THROW(PresetCatalog(Sources{{"a", R"({"name": "b", "duration_s": 1})"}}),
               std::runtime_error);
  EXPECT_THROW(PresetCatalog(Sources{{"a", R"({"name": "a", "bogus": 1})"}}), std::runtime_error);
}

}  // namespace
}  // namespace orbitlab::server
