#include "server/api/json_mapping.h"

#include <gtest/gtest.h>

#include "orbitlab/v1/orbitlab.pb.h"

namespace orbitlab::server {
namespace {

JsonError parse_error(const std::string& json) {
  v1::JobSpec spec;
  JsonError error;
  EXPECT_FALSE(from_json(json, spec, error)) << json;
  return error;
}

TEST(JsonMapping, AcceptsProtoFieldNamesAndEnumNames) {
  v1::JobSpec spec;
  JsonError error;
  ASSERT_TRUE(from_json(R"({"duration_s": 60, "sample_interval_s": 10,
      "orbit": {"perigee_altitude_km": 400, "apogee_altitude_km": 450, "gravity": "GRAVITY_J2"}})",
                        spec, error))
      << error.text();
  EXPECT_EQ(spec.duration_s(), 60);
  EXPECT_TRUE(spec.orbit().has_perigee_altitude_km());
  EXPECT_FALSE(spec.orbit().has_semi_major_axis_km());
  EXPECT_EQ(spec.orbit().gravity(), v1::OrbitScenario::GRAVITY_J2);
}

TEST(JsonMapping, NamesThePathOfUnknownAndMistypedFields) {
  EXPECT_EQ(parse_error(R"({"durration_s": 60})").path, "durration_s");
  EXPECT_EQ(parse_error(R"({"orbit": {"perigee_km": 400}})").path, "orbit.perigee_km");
  const JsonError typed = parse_error(R"({"duration_s": "a day"})");
  EXPECT_EQ(typed.path, "");  // a string is JSON-legal for a double; protobuf rejects its text
  EXPECT_EQ(parse_error(R"({"name": 5})").path, "name");
  EXPECT_EQ(parse_error(R"({"orbit": []})").path, "orbit");
  EXPECT_EQ(parse_error(R"({"orbit": {"gravity": "GRAVITY_MOON"}})").path, "orbit.gravity");
}

// A spec of the old flat inspection layout is told that the field moved, not just "unknown".
TEST(JsonMapping, AFieldTheApiMovedSaysSo) {
  const JsonError moved = parse_error(R"({"inspection": {"mode": "MODE_MONTE_CARLO", "runs": 10}})");
  EXPECT_EQ(moved.path, "inspection.mode");
  EXPECT_NE(moved.message.find("upgrade-spec"), std::string::npos) << moved.message;
  EXPECT_EQ(parse_error(R"({"inspection": {"monte_carlo": {"runz": 10}}})").message, "unknown field");
}

TEST(JsonMapping, RejectsMalformedAndTooDeepDocuments) {
  EXPECT_NE(parse_error(R"({"duration_s": )").message.find("malformed JSON"), std::string::npos);
  EXPECT_NE(parse_error("[1, 2]").message.find("expected a JSON object"), std::string::npos);
  const std::string deep = std::string(100, '[') + std::string(100, ']');
  EXPECT_NE(parse_error(R"({"name": )" + deep + "}").message.find("deeper"), std::string::npos);
  // Found by tests/fuzz/json_spec_fuzzer: a number past a double threw out of the parser (500).
  EXPECT_NE(parse_error(R"({"duration_s": 2e308})").message.find("number overflow"), std::string::npos);
}

TEST(JsonMapping, OutputUsesProtoNamesAndPrintsDefaults) {
  v1::Job job;
  job.set_id("j1");
  job.set_state(v1::JOB_STATE_QUEUED);
  const std::string json = to_json(job);
  EXPECT_NE(json.find(R"("state":"JOB_STATE_QUEUED")"), std::string::npos) << json;
  EXPECT_NE(json.find(R"("progress":0)"), std::string::npos) << json;
  EXPECT_NE(json.find(R"("created_unix_ms")"), std::string::npos) << json;
}

}  // namespace
}  // namespace orbitlab::server
