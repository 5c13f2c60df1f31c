#include "server/api/openapi.h"

#include <functional>
#include <string>

#include <gtest/gtest.h>

#include "orbitlab/v1/orbitlab.pb.h"
#include "server/api/openapi_document.h"

namespace orbitlab::server {
namespace {

using nlohmann::json;

// The compiled-in descriptors (no comments): the structure of the document.
json document_of_generated_pool() {
  v1::JobSpec::descriptor();  // the pool holds orbitlab.v1 once a message of it is used
  return openapi_document(*google::protobuf::DescriptorPool::generated_pool(), rest_routes(), "9.9.9");
}

void each_ref(const json& node, const std::function<void(const std::string&)>& visit) {
  if (node.is_object()) {
    for (const auto& [key, value] : node.items()) {
      if (key == "$ref" && value.is_string()) visit(value.get<std::string>());
      each_ref(value, visit);
    }
  } else if (node.is_array()) {
    for (const auto& value : node) each_ref(value, visit);
  }
}

// "#/components/schemas/X" -> document["components"]["schemas"]["X"] (names hold dots, not slashes).
const json* resolve(const json& document, const std::string& ref) {
  if (ref.rfind("#/", 0) != 0) return nullptr;
  const json* node = &document;
  std::size_t begin = 2;
  while (begin <= ref.size()) {
    const std::size_t end = std::min(ref.find('/', begin), ref.size());
    const std::string key = ref.substr(begin, end - begin);
    if (!node->is_object() || !node->contains(key)) return nullptr;
    node = &(*node)[key];
    begin = end + 1;
  }
  return node;
}

TEST(OpenApiTest, EveryReferenceResolves) {
  const json document = document_of_generated_pool();
  std::size_t refs = 0;
  each_ref(document, [&](const std::string& ref) {
    ++refs;
    EXPECT_NE(resolve(document, ref), nullptr) << ref;
  });
  EXPECT_GT(refs, 50u);
  EXPECT_EQ(document["info"]["version"], "9.9.9");
}

TEST(OpenApiTest, SchemasFollowProtobufsJsonMapping) {
  const json schemas = document_of_generated_pool()["components"]["schemas"];
  const json& job = schemas["orbitlab.v1.Job"];
  EXPECT_EQ(job["additionalProperties"], false);  // unknown fields are refused
  EXPECT_EQ(job["properties"]["created_unix_ms"]["type"], "string");  // int64 as a string
  EXPECT_EQ(job["properties"]["progress"]["type"], "number");
  EXPECT_EQ(job["properties"]["result_formats"]["type"], "array");
  EXPECT_EQ(job["properties"]["state"]["$ref"], "#/components/schemas/orbitlab.v1.JobState");
  EXPECT_EQ(schemas["orbitlab.v1.JobState"]["enum"][3], "JOB_STATE_SUCCEEDED");
  // The scenario oneof is listed; proto3 optional fields say so.
  const json& spec = schemas["orbitlab.v1.JobSpec"];
  const json scenarios = spec["x-oneof"].begin().value();
  EXPECT_NE(std::find(scenarios.begin(), scenarios.end(), "inspection"), scenarios.end());
  EXPECT_NE(schemas["orbitlab.v1.OrbitScenario"]["properties"]["eccentricity"]["description"].get<std::string>().find("Optional"),
            std::string::npos);
  // A message reaching itself or others many times is one component.
  EXPECT_TRUE(schemas.contains("orbitlab.v1.InspectionScenario"));
  EXPECT_TRUE(schemas.contains("Error"));
}

TEST(OpenApiTest, RoutesBecomeOperations) {
  const json paths = document_of_generated_pool()["paths"];
  const json& submit = paths["/v1/jobs"]["post"];
  EXPECT_EQ(submit["requestBody"]["content"]["application/json"]["schema"]["$ref"], "#/components/schemas/orbitlab.v1.JobSpec");
  EXPECT_TRUE(submit["responses"].contains("201"));
  EXPECT_TRUE(submit["responses"].contains("401"));
  const json& result = paths["/v1/jobs/{id}/result"]["get"];
  EXPECT_EQ(result["parameters"][0]["in"], "path");
  EXPECT_TRUE(result["responses"]["200"]["content"].contains("application/ccsds-oem"));
  EXPECT_EQ(result["security"].size(), 3u);  // bearer, ?access_token=, or none on a server without tokens
  EXPECT_TRUE(paths["/healthz"]["get"]["security"].empty());
  EXPECT_TRUE(paths["/v1/jobs/{id}/events"]["get"]["responses"]["200"]["content"].contains("text/event-stream"));
}

TEST(OpenApiTest, ARouteNamingAnUnknownMessageIsAnError) {
  std::vector<RouteSpec> routes = {rest_routes().front()};
  routes[0].request_message = "orbitlab.v1.NoSuchMessage";
  EXPECT_THROW(openapi_document(*google::protobuf::DescriptorPool::generated_pool(), routes, "1"), std::runtime_error);
}

// The build's document comes from the descriptor set with comments: the proto's words reach it.
TEST(OpenApiTest, TheServedDocumentCarriesTheProtosComments) {
  const json document = json::parse(openapi_document_text());
  const std::string progress = document["components"]["schemas"]["orbitlab.v1.Job"]["properties"]["progress"]["description"];
  EXPECT_NE(progress.find("simulated time / total"), std::string::npos);
  // The submit body's example is a preset, so that "Try it out" runs a real job.
  const json example = document["paths"]["/v1/jobs"]["post"]["requestBody"]["content"]["application/json"]["example"];
  EXPECT_TRUE(example.contains("orbit"));
}

}  // namespace
}  // namespace orbitlab::server
