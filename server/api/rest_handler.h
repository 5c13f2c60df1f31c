#pragma once
// RestHandler: the REST API of the README as a function of the request — (method, path, query,
// headers, body) → (status, headers, body) — with no sockets and no HTTP library, so every route
// is unit-tested directly (tests/unit/server/api/rest_handler_test.cpp) and a transport only
// adapts it (rest_gateway.cpp: Boost.Beast). Owns: routing (by the table of rest_routes.h), admission (bearer tokens, rate
// limits), the JSON mapping of requests and answers, error bodies, result formats, the SSE
// stream and the dashboard's static files.
// Promises:
//  - errors are JSON bodies {"error": {code, status, message, fields}} with the README's codes;
//  - every /v1 route and /metrics admit their caller first (401 UNAUTHENTICATED, 429 with
//    Retry-After); health probes and the dashboard's files are open;
//  - a streamed body (SSE) is a producer the transport pulls; a pull never waits for news (it
//    appends nothing when there is none, and the transport asks again shortly), so streams hold
//    no thread between pulls and shutdown is never held up;
//  - a static file is served only from inside the web root.
// Never: throw to the transport (every exception becomes a 500 body), block on a job's worker.

#include <atomic>
#include <functional>
#include <map>
#include <mutex>
#include <optional>
#include <string>
#include <string_view>
#include <unordered_map>
#include <utility>
#include <vector>

#include "server/api/rest_routes.h"
#include "server/auth/access_tokens.h"
#include "server/config.h"
#include "server/jobs/job_manager.h"
#include "server/presets.h"
#include "server/util/metrics.h"

namespace orbitlab::server {

struct CaseInsensitiveLess {
  bool operator()(std::string_view a, std::string_view b) const;
  using is_transparent = void;
};
using HttpHeaders = std::multimap<std::string, std::string, CaseInsensitiveLess>;

struct HttpRequest {
  std::string method;  // "GET", "POST", ...
  std::string path;    // decoded, without the query
  std::multimap<std::string, std::string> query;  // decoded
  HttpHeaders headers;
  std::string body;

  // "/v1/jobs?state=QUEUED" split and percent-decoded (a transport that has the raw target).
  static HttpRequest from_target(std::string method, std::string_view target);
  std::string header(std::string_view name) const;  // "" when absent
  bool has_header(std::string_view name) const { return headers.find(name) != headers.end(); }
  std::optional<std::string> param(std::string_view name) const;
};

struct HttpResponse {
  // Appends the next piece of a streamed body to `out`, or nothing if none is ready yet (the
  // transport pulls again after a short wait); returns false when the body is complete (after
  // appending its last piece, possibly empty). Never blocks waiting for data.
  using Producer = std::function<bool(std::string& out)>;

  int status = 200;
  HttpHeaders headers;
  std::string content_type;
  std::string body;   // the whole body, unless `producer` is set
  Producer producer;  // a streamed body (Server-Sent Events), pulled until it returns false

  std::string header(std::string_view name) const;
};

// Route label for metrics: the route table's path template, whatever the ids and names in the
// path, and one for every path no route serves, so that no client can make the series grow.
std::string route_label(const std::string& path);

// A JSON error body with the README's shape; `fields` are (path, message) pairs.
HttpResponse error_response(int status, const std::string& code, const std::string& message,
                            const std::vector<std::pair<std::string, std::string>>& fields = {});

class RestHandler {
 public:
  RestHandler(JobManager& manager, const PresetCatalog& presets, Metrics& metrics, Authenticator& auth,
              const ServerConfig& config);

  HttpResponse handle(const HttpRequest& request) const;

  // From now on /readyz answers 503 and open event streams end at their next pull.
  void stop() { stopping_ = true; }

 private:
  HttpResponse dispatch(const HttpRequest& request) const;
  HttpResponse serve(RouteId route, const HttpRequest& request, const std::vector<std::string>& parameters,
                     const Caller& caller) const;
  bool host_allowed(const HttpRequest& request) const;
  // The request's Origin when --cors-origin lets its pages call the API, else nullopt.
  std::optional<std::string> cors_origin(const HttpRequest& request) const;
  HttpResponse handle_admitted_origin(const HttpRequest& request, const std::optional<std::string>& origin) const;
  // The caller, or the 401/429 answer. `query_token`: also take ?access_token= (EventSource and
  // download links cannot set headers).
  std::optional<Caller> admit(const HttpRequest& request, HttpResponse& refusal, bool query_token = false) const;

  HttpResponse submit_job(const HttpRequest& request, const Caller& caller) const;
  HttpResponse list_jobs(const HttpRequest& request, const Caller& caller) const;
  HttpResponse job_result(const HttpRequest& request, const std::string& id, const Caller& caller) const;
  HttpResponse job_result_header(const std::string& id, const Caller& caller) const;
  HttpResponse job_events(const std::string& id, const Caller& caller) const;
  HttpResponse preset(const std::string& name) const;
  HttpResponse whoami(const Caller& caller) const;
  HttpResponse readiness() const;
  HttpResponse openapi(const HttpRequest& request) const;
  HttpResponse static_file(const HttpRequest& request) const;

  JobManager& manager_;
  const PresetCatalog& presets_;
  Metrics& metrics_;
  Authenticator& auth_;
  // A status event's job as JSON, encoded once for all its watchers: every progress step goes to
  // each of them, and protobuf's JSON printer is slow. Keyed by job id, checked by its bytes.
  std::string cached_job_json(const v1::Job& job) const;

  const ServerConfig& config_;
  std::atomic<bool> stopping_{false};
  mutable std::mutex job_json_mutex_;
  mutable std::unordered_map<std::string, std::pair<std::string, std::string>> job_json_;  // id -> (bytes, JSON)
};

}  // namespace orbitlab::server
