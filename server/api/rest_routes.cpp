#include "server/api/rest_routes.h"

namespace orbitlab::server {

namespace {

constexpr const char* kJson = "application/json";

const char* kWhoamiSchema = R"json({"type": "object", "properties": {
  "tenant": {"type": "string", "description": "The caller's tenant; empty for an operator or when the server takes no tokens"},
  "admin": {"type": "boolean", "description": "An operator's token (or no tokens on the server)"},
  "tokens_required": {"type": "boolean", "description": "Whether the server was started with --tokens"}}})json";

const char* kHealthSchema = R"json({"type": "object", "properties": {"status": {"type": "string", "enum": ["ok"]}}})json";

const char* kReadinessSchema = R"json({"type": "object", "properties": {
  "status": {"type": "string", "enum": ["ready", "not ready"]},
  "store": {"type": "string", "enum": ["writable", "unreachable", "writes failing"],
            "description": "A shared (PostgreSQL) store that is away leaves the replica ready: 'unreachable'"},
  "queue_depth": {"type": "integer"},
  "workers": {"type": "integer"},
  "busy_workers": {"type": "integer"}}})json";

const char* kOpenApiSchema = R"json({"type": "object", "description": "An OpenAPI 3.0 document"})json";

const char* kProtobufSchema = R"json({"type": "string", "format": "binary", "description": "orbitlab.v1.Result, protobuf-encoded"})json";

const char* kCzmlSchema = R"json({"type": "array", "items": {"type": "object"},
  "description": "With format=czml: a CZML document (packets) for CesiumJS"})json";

}  // namespace

// Answers: {status, media type, message or schema, description}; errors are added by the generator.
RouteAnswer json_message(int status, const char* message, const char* description) {
  return {.status = status, .media_type = kJson, .message = message, .description = description};
}
RouteAnswer json_schema(int status, const char* schema, const char* description) {
  return {.status = status, .media_type = kJson, .schema_json = schema, .description = description};
}
RouteAnswer text(const char* media_type, const char* description, const char* schema = "") {
  return {.status = 200, .media_type = media_type, .schema_json = schema, .description = description};
}

const std::vector<RouteSpec>& rest_routes() {
  static const std::vector<RouteSpec> routes = {
      {.id = RouteId::kSubmitJob, .method = "POST", .path = "/v1/jobs", .access = RouteAccess::kCaller,
       .operation_id = "submitJob", .summary = "Submit a job",
       .description = "The body is a JobSpec: name, description, duration_s, sample_interval_s, seed and one scenario "
                      "(orbit, attitude, attitude_analysis, inspection). The job is on disk before it is acknowledged. "
                      "400 lists the offending fields by path; 429 with Retry-After when the queue is full; 413 when "
                      "the body is larger than --max-body-bytes.",
       .request_message = "orbitlab.v1.JobSpec", .request_example = "orbit-leo-j2-1day",
       .answers = {json_message(201, "orbitlab.v1.Job", "Accepted; Location names the job")}},
      {.id = RouteId::kListJobs, .method = "GET", .path = "/v1/jobs", .access = RouteAccess::kCaller,
       .operation_id = "listJobs", .summary = "List jobs, newest first",
       .description = "A tenant sees its own jobs; an operator sees all.",
       .query = {{.name = "state", .type = "string",
                  .description = "Only jobs in this state (JOB_STATE_QUEUED, or QUEUED without the prefix)",
                  .enum_message = "orbitlab.v1.JobState"},
                 {.name = "kind", .type = "string", .description = "Only jobs of this kind",
                  .values = {"orbit", "attitude", "attitude_analysis", "inspection"}},
                 {.name = "name", .type = "string",
                  .description = "Only jobs whose spec.name begins with this (byte for byte, case matters)"},
                 {.name = "page_size", .type = "integer", .description = "Jobs per page (0: the default, 50; at most 500)",
                  .minimum = 0},
                 {.name = "page_token", .type = "string", .description = "The next_page_token of the previous page"}},
       .answers = {json_message(200, "orbitlab.v1.ListJobsResponse", "A page of jobs")}},
      {.id = RouteId::kGetJob, .method = "GET", .path = "/v1/jobs/{id}", .access = RouteAccess::kCaller,
       .operation_id = "getJob", .summary = "One job",
       .description = "Its state, live progress (simulated time / total) and result_formats.",
       .answers = {json_message(200, "orbitlab.v1.Job", "The job")}},
      {.id = RouteId::kCancelJob, .method = "POST", .path = "/v1/jobs/{id}:cancel", .access = RouteAccess::kCaller,
       .operation_id = "cancelJob", .summary = "Cancel a job",
       .description = "A queued job is cancelled at once, a running one within a second; 409 if it already finished.",
       .answers = {json_message(200, "orbitlab.v1.Job", "The job, cancelled")}},
      {.id = RouteId::kDeleteJob, .method = "DELETE", .path = "/v1/jobs/{id}", .access = RouteAccess::kCaller,
       .operation_id = "deleteJob", .summary = "Delete a finished job and its result",
       .description = "A succeeded, failed or cancelled job goes with its result, and the store gives the space "
                      "back; 409 while it is queued or running (cancel it first).",
       .answers = {{.status = 204, .description = "Deleted"}}},
      {.id = RouteId::kJobResult, .method = "GET", .path = "/v1/jobs/{id}/result",
       .access = RouteAccess::kCallerOrQueryToken, .operation_id = "getJobResult",
       .summary = "A job's result, in one of its formats",
       .description = "Summary and samples, streamed from the store. The formats a job offers are its result_formats; "
                      "409 if the job has no result or the format does not apply to its kind. ETag on a finished "
                      "result (If-None-Match gives 304). A job that failed or was cancelled while it ran "
                      "keeps its samples up to where it stopped: its result is partial (Result.partial, the "
                      "header Orbitlab-Result: partial, file names <id>-partial.<format>), without a summary.",
       .query = {{.name = "format", .type = "string",
                  .description = "json (default; protobuf with Accept: application/x-protobuf), csv, summary_csv (one "
                                 "metric a row), oem (CCSDS OEM 3.0, orbit jobs), aem (CCSDS AEM 2.0, full-model "
                                 "attitude jobs), czml (CesiumJS), protobuf",
                  .values = {"json", "csv", "summary_csv", "oem", "aem", "czml", "protobuf"}},
                 {.name = "frame", .type = "string",
                  .description = "The inertial frame of an OEM or AEM: EME2000 (default), GCRF, or MOD (the engine's "
                                 "own). Only with format oem or aem",
                  .values = {"EME2000", "GCRF", "MOD"}},
                 {.name = "max_points", .type = "integer",
                  .description = "At most this many evenly spaced samples, both ends kept (json, csv, protobuf); the "
                                 "summary stays the whole run's",
                  .minimum = 2}},
       .answers = {json_message(200, "orbitlab.v1.Result", "format=json: the Result"),
                   json_schema(200, kCzmlSchema, "format=czml"),
                   text("application/x-protobuf", "format=protobuf: the Result's protobuf encoding", kProtobufSchema),
                   text("text/csv", "format=csv: t_s (or the abscissa) and one column a quantity; format=summary_csv: "
                                    "name,value,unit,group,quantity,series,index,value_name,value_kind,at,at_unit"),
                   text("application/ccsds-oem", "format=oem: CCSDS 502.0-B-3 KVN"),
                   text("application/ccsds-aem", "format=aem: CCSDS 504.0-B-2 KVN"),
                   {.status = 304, .description = "Not modified (If-None-Match matched the ETag)"}},
       .request_headers = {"If-None-Match"}},
      {.id = RouteId::kJobResultHeader, .method = "GET", .path = "/v1/jobs/{id}/result/header",
       .access = RouteAccess::kCaller, .operation_id = "getJobResultHeader",
       .summary = "A job's result without its samples",
       .description = "Summary, columns and abscissa: a few KB however long the job; 409 as for the result.",
       .answers = {json_message(200, "orbitlab.v1.Result", "The Result with samples left out")}},
      {.id = RouteId::kJobEvents, .method = "GET", .path = "/v1/jobs/{id}/events",
       .access = RouteAccess::kCallerOrQueryToken, .operation_id = "watchJob",
       .summary = "A job's live events (Server-Sent Events)",
       .description = "Events `status`, `samples` and, for a campaign run as units, `unit_rows`; each data line is a "
                      "JobEvent as JSON and each event's id its sequence. A late subscriber first gets everything "
                      "already produced. A keep-alive comment follows a second of silence; the stream ends after the "
                      "final status.",
       .answers = {{.status = 200, .media_type = "text/event-stream", .message = "orbitlab.v1.JobEvent",
                    .description = "The event stream", .event_stream = true}}},
      {.id = RouteId::kListPresets, .method = "GET", .path = "/v1/presets", .access = RouteAccess::kCaller,
       .operation_id = "listPresets", .summary = "The example jobs",
       .description = "Every preset's spec is accepted unchanged by POST /v1/jobs.",
       .answers = {json_message(200, "orbitlab.v1.ListPresetsResponse", "Every preset")}},
      {.id = RouteId::kGetPreset, .method = "GET", .path = "/v1/presets/{name}", .access = RouteAccess::kCaller,
       .operation_id = "getPreset", .summary = "One example job", .description = "404 for an unknown name.",
       .answers = {json_message(200, "orbitlab.v1.Preset", "The preset")}},
      {.id = RouteId::kWhoami, .method = "GET", .path = "/v1/whoami", .access = RouteAccess::kCaller,
       .operation_id = "whoami", .summary = "Who the presented token stands for",
       .answers = {json_schema(200, kWhoamiSchema, "The caller")}},
      {.id = RouteId::kOpenApi, .method = "GET", .path = "/v1/openapi.json", .access = RouteAccess::kOpen,
       .operation_id = "getOpenApi", .summary = "This document",
       .description = "Generated at build time from the proto's descriptors and the server's route table.",
       .answers = {json_schema(200, kOpenApiSchema, "The OpenAPI document")}},
      {.id = RouteId::kHealth, .method = "GET", .path = "/healthz", .access = RouteAccess::kOpen,
       .operation_id = "health", .summary = "Liveness", .answers = {json_schema(200, kHealthSchema, "The process answers")}},
      {.id = RouteId::kReadiness, .method = "GET", .path = "/readyz", .access = RouteAccess::kOpen,
       .operation_id = "readiness", .summary = "Readiness",
       .description = "503 while the server stops or its own store fails writes.",
       .answers = {json_schema(200, kReadinessSchema, "Ready to take jobs"),
                   json_schema(503, kReadinessSchema, "Not ready, and why")}},
      {.id = RouteId::kMetrics, .method = "GET", .path = "/metrics", .access = RouteAccess::kAdmin,
       .operation_id = "metrics", .summary = "Prometheus metrics",
       .description = "Jobs by state, queue depth, workers, run durations, requests by route and code with latency "
                      "histograms, rate-limited requests, store errors. An operator's token when the server has tokens.",
       .answers = {text("text/plain; version=0.0.4", "Prometheus text exposition")}},
  };
  return routes;
}

const std::vector<std::pair<std::string, std::string>>& path_parameters() {
  static const std::vector<std::pair<std::string, std::string>> parameters = {
      {"id", "A job's id, as POST /v1/jobs answered it"},
      {"name", "A preset's name (GET /v1/presets lists them)"},
  };
  return parameters;
}

const char* error_body_schema_json() {
  return R"json({"type": "object", "required": ["error"], "properties": {"error": {"type": "object",
  "required": ["code", "status", "message"], "properties": {
    "code": {"type": "integer", "description": "The HTTP status"},
    "status": {"type": "string", "description": "The gRPC-style code",
               "enum": ["INVALID_ARGUMENT", "UNAUTHENTICATED", "PERMISSION_DENIED", "NOT_FOUND", "DEADLINE_EXCEEDED",
                        "FAILED_PRECONDITION", "RESOURCE_EXHAUSTED", "UNAVAILABLE", "INTERNAL"]},
    "message": {"type": "string"},
    "fields": {"type": "array", "description": "The offending fields of a 400, by JSON path",
               "items": {"type": "object", "required": ["path", "message"],
                         "properties": {"path": {"type": "string", "example": "orbit.eccentricity"}, "message": {"type": "string"}}}}}}}})json";
}

std::string route_regex(const std::string& path_template) {
  std::string out = "^";
  for (std::size_t i = 0; i < path_template.size(); ++i) {
    const char c = path_template[i];
    if (c == '{') {
      i = path_template.find('}', i);
      out += "([^/:]+)";
    } else {
      if (std::string_view(".[]()*+?^$|\\").find(c) != std::string_view::npos) out += '\\';
      out += c;
    }
  }
  return out + "$";
}

}  // namespace orbitlab::server
