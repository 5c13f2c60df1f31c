#pragma once
// The OpenAPI 3.0 document of the REST API, built from the proto's descriptors (messages,
// fields, enums and their comments, as protoc --descriptor_set_out --include_source_info gives
// them) and the route table (rest_routes.h). The build runs it (orbitlab-openapi) and compiles
// the text into the server (openapi_document.h), which serves it at GET /v1/openapi.json.
// Schemas follow protobuf's JSON mapping as the REST gateway prints it: proto field names,
// 64-bit integers as strings, enums by name, unknown fields refused (additionalProperties false).
// A generator of our own: Debian's protoc-gen-swagger refuses proto3 `optional` and writes
// Swagger 2.0 only.

#include <map>
#include <string>
#include <vector>

#include <google/protobuf/descriptor.h>
#include <nlohmann/json.hpp>

#include "server/api/rest_routes.h"

namespace orbitlab::server {

// `examples`: request bodies by preset name (a route's request_example); a route whose example
// is not among them goes without. Throws std::runtime_error when a route names a message or
// enum the pool does not have.
nlohmann::json openapi_document(const google::protobuf::DescriptorPool& pool, const std::vector<RouteSpec>& routes,
                                const std::string& version,
                                const std::map<std::string, nlohmann::json>& examples = {});

}  // namespace orbitlab::server
