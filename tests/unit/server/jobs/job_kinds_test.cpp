#include "server/jobs/job_kinds.h"

#include <set>

#include <gtest/gtest.h>

#include "orbitlab/store/schema3.pb.h"
#include "server/api/json_mapping.h"
#include "server/jobs/scenario_runner.h"

namespace orbitlab::server {
namespace {

// Every member of JobSpec's `scenario` oneof has exactly one entry, and no entry is left over.
TEST(JobKinds, OneEntryPerScenarioOfTheProto) {
  const auto* oneof = v1::JobSpec::descriptor()->FindOneofByName("scenario");
  ASSERT_NE(oneof, nullptr);
  std::set<std::string> names;
  for (int k = 0; k < oneof->field_count(); ++k) {
    const auto scenario_case = static_cast<v1::JobSpec::ScenarioCase>(oneof->field(k)->number());
    const JobKind* kind = find_job_kind(scenario_case);
    ASSERT_NE(kind, nullptr) << oneof->field(k)->name();
    EXPECT_EQ(kind->name, oneof->field(k)->name());
    names.insert(kind->name);
  }
  EXPECT_EQ(names.size(), job_kinds().size());
  EXPECT_EQ(find_job_kind(v1::JobSpec::SCENARIO_NOT_SET), nullptr);
}

TEST(JobKinds, ResultFormatsComeFromTheKind) {
  v1::JobSpec orbit;
  orbit.mutable_orbit();
  EXPECT_EQ(result_formats(orbit), (std::vector<std::string>{"json", "csv", "summary_csv", "protobuf", "oem", "czml"}));

  v1::JobSpec attitude;
  attitude.mutable_attitude();  // `model` unset: the full model runs, so the AEM applies
  EXPECT_TRUE(offers_format(attitude, "aem"));
  EXPECT_TRUE(offers_format(attitude, "czml"));
  attitude.mutable_attitude()->set_model(v1::AttitudeScenario::MODEL_SIMPLIFIED);
  EXPECT_FALSE(offers_format(attitude, "aem"));
  EXPECT_FALSE(offers_format(attitude, "czml"));

  v1::JobSpec inspection;
  inspection.mutable_inspection();
  EXPECT_EQ(result_formats(inspection), (std::vector<std::string>{"json", "csv", "summary_csv", "protobuf"}));
  v1::JobSpec analysis;
  analysis.mutable_attitude_analysis();  // gains and roots: a summary, no samples to put in a CSV
  EXPECT_EQ(result_formats(analysis), (std::vector<std::string>{"json", "summary_csv", "protobuf"}));
  EXPECT_TRUE(result_formats(v1::JobSpec()).empty());
}

TEST(JobKinds, ASpecWithoutScenarioNamesEveryKind) {
  v1::JobSpec spec;
  spec.set_duration_s(60);
  spec.set_sample_interval_s(10);
  const auto errors = validate_spec(spec, {});
  ASSERT_EQ(errors.size(), 1u);
  EXPECT_EQ(errors[0].path, "scenario");
  EXPECT_EQ(errors[0].message, "required: set one scenario kind (orbit, attitude, attitude_analysis, inspection)");
  EXPECT_EQ(scenario_kind(spec), "");
}

// A gRPC client built from the old proto sends the flat inspection fields as numbers this
// server no longer has: refused with the reason, not run as a passive flight of the target.
TEST(JobKinds, FieldsTheServerDoesNotKnowAreRefusedNotDropped) {
  store::schema3::JobSpec old;
  old.mutable_inspection()->set_mode(store::schema3::InspectionScenario::MODE_MONTE_CARLO);
  old.mutable_inspection()->set_runs(100);
  v1::JobSpec spec;
  ASSERT_TRUE(spec.ParseFromString(old.SerializeAsString()));
  spec.set_duration_s(86400);
  ASSERT_TRUE(spec.has_inspection());
  auto errors = validate_spec(spec, {});
  ASSERT_EQ(errors.size(), 1u);
  EXPECT_EQ(errors[0].path, "inspection");
  EXPECT_NE(errors[0].message.find("no longer part of the API"), std::string::npos) << errors[0].message;

  v1::JobSpec newer;
  auto* target = newer.mutable_inspection()->mutable_target();
  target->GetReflection()->MutableUnknownFields(target)->AddVarint(999, 1);
  errors = validate_spec(newer, {});
  ASSERT_EQ(errors.size(), 1u);
  EXPECT_EQ(errors[0].path, "inspection.target");
  EXPECT_NE(errors[0].message.find("not known to this server"), std::string::npos) << errors[0].message;
}

// #14 item 6: an enum value the proto does not name (a number over JSON or gRPC) is refused at
// submission with its path, wherever it sits, instead of running as the enum's default.
TEST(JobKinds, EnumValuesTheProtoDoesNotNameAreRefusedWithTheirPath) {
  const std::pair<const char*, const char*> cases[] = {
      {R"({"duration_s": 60, "sample_interval_s": 10, "attitude": {"law": 999}})", "attitude.law"},
      {R"({"duration_s": 60, "sample_interval_s": 10, "attitude": {"model": "MODEL_FULL", "orbit": {"gravity": 42}}})",
       "attitude.orbit.gravity"},
      {R"({"duration_s": 60, "sample_interval_s": 10, "orbit": {"perigee_altitude_km": 400, "apogee_altitude_km": 400,
           "integrator": 7}})", "orbit.integrator"},
      {R"({"attitude_analysis": {"analysis": 9}})", "attitude_analysis.analysis"},
      {R"({"duration_s": 60, "sample_interval_s": 10, "inspection": {"start": {"velocity": 9}}})", "inspection.start.velocity"},
      {R"({"sample_interval_s": 10, "inspection": {"continuous_control": {"cases": [{"label": "a"},
           {"label": "b", "control": {"law": 5}}]}}})", "inspection.continuous_control.cases[1].control.law"},
  };
  for (const auto& [json, path] : cases) {
    v1::JobSpec spec;
    JsonError parse;
    ASSERT_TRUE(from_json(json, spec, parse)) << json << ": " << parse.text();
    const auto errors = validate_spec(spec, {});
    ASSERT_EQ(errors.size(), 1u) << json;
    EXPECT_EQ(errors[0].path, path);
    EXPECT_NE(errors[0].message.find("is not a value of"), std::string::npos) << errors[0].message;
  }
  EXPECT_EQ(unknown_enum_value(*v1::JobState_descriptor(), 77).substr(0, 28), "77 is not a value of JobStat");
}

}  // namespace
}  // namespace orbitlab::server
