#pragma once
// The REST API's routes as data: the one list that RestHandler dispatches on and that the
// build's OpenAPI generator (server/api/openapi.*) describes, so the document cannot drift from
// what the server answers. Plain data, no HTTP and no protobuf: the generator links only this.
// Adding a route: an entry here, its RouteId case in RestHandler::serve (the compiler warns of
// a missing case), a test in rest_handler_test.cpp.

#include <optional>
#include <string>
#include <utility>
#include <vector>

namespace orbitlab::server {

enum class RouteId {
  kSubmitJob,
  kListJobs,
  kGetJob,
  kCancelJob,
  kDeleteJob,
  kJobResult,
  kJobResultHeader,
  kJobEvents,
  kListPresets,
  kGetPreset,
  kWhoami,
  kOpenApi,
  kHealth,
  kReadiness,
  kMetrics,
};

enum class RouteAccess {
  kOpen,                // no token asked for (probes, the API description)
  kCaller,              // a bearer token when the server has tokens (else everyone is an operator)
  kCallerOrQueryToken,  // also ?access_token= (EventSource and download links cannot set headers)
  kAdmin,               // an operator's token
};

struct QueryParameter {
  std::string name;
  std::string type;                      // "string", "integer" or "boolean"
  std::string description;
  std::vector<std::string> values = {};  // the accepted values, when enumerated (the handler refuses others)
  std::string enum_message = {};         // or: a proto enum whose names are accepted (documented from it)
  std::optional<long> minimum = {};
};

// One answer a route gives (errors are described once, for every route).
struct RouteAnswer {
  int status;
  std::string media_type = {};  // none: no body (304)
  // The body's schema: a proto message by full name, or a JSON Schema as text, or neither
  // (free-form text, e.g. CSV).
  std::string message = {};
  std::string schema_json = {};
  std::string description = {};
  bool event_stream = false;  // Server-Sent Events whose data lines are `message` as JSON
};

struct RouteSpec {
  RouteId id;
  std::string method;  // "GET" or "POST" (HEAD is answered as GET)
  std::string path;    // OpenAPI template: "/v1/jobs/{id}:cancel"; parameters match [^/:]+
  RouteAccess access;
  std::string operation_id;
  std::string summary;
  std::string description = {};
  std::string request_message = {};  // the JSON body's proto message, or "" for none
  std::string request_example = {};  // a preset whose spec is the body's example ("Try it out" runs it)
  std::vector<QueryParameter> query = {};
  std::vector<RouteAnswer> answers = {};
  std::vector<std::string> request_headers = {};  // optional headers the route reads (documented)
};

const std::vector<RouteSpec>& rest_routes();

// What each {parameter} of the paths means (name, description).
const std::vector<std::pair<std::string, std::string>>& path_parameters();

// The JSON Schema of every error body ({"error": {code, status, message, fields}}).
const char* error_body_schema_json();

// The route's path as an ECMAScript regex over the decoded path, one group per {parameter}.
std::string route_regex(const std::string& path_template);

}  // namespace orbitlab::server
