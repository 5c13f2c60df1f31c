#pragma once
// RestGateway: the REST routes of the README on cpp-httplib, mapping JSON bodies to the same
// protobuf messages as gRPC, plus the SSE event stream, health, metrics and the dashboard's
// static files. Errors are JSON bodies {"error": {code, status, message, fields}}. Every /v1
// route and /metrics admit their caller first (Authorization: Bearer; 401 UNAUTHENTICATED,
// 429 RESOURCE_EXHAUSTED with Retry-After); health probes and the dashboard's files are open.
// SSE streams each hold one HTTP thread and read through a JobWatch cursor, so a slow reader
// never holds up a worker.

#include <atomic>
#include <memory>
#include <string>

#include "server/auth/access_tokens.h"
#include "server/config.h"
#include "server/jobs/job_manager.h"
#include "server/presets.h"
#include "server/util/metrics.h"

namespace httplib {
class Server;
struct Request;
struct Response;
}

namespace orbitlab::server {

class RestGateway {
 public:
  RestGateway(JobManager& manager, const PresetCatalog& presets, Metrics& metrics,
              Authenticator& auth, const ServerConfig& config);
  ~RestGateway();
  // Binds the listening socket; returns the port (the chosen one for port 0). Throws on failure.
  int bind(const std::string& host, int port);
  // Serves until stop(); blocking.
  void serve();
  void stop();

 private:
  void install_routes();
  // The request's caller, or nullopt with a 401/429 answer already in `res`. `query_token`:
  // also take ?access_token= (EventSource and download links cannot set headers).
  std::optional<Caller> admit(const httplib::Request& req, httplib::Response& res, bool query_token = false);
  JobManager& manager_;
  const PresetCatalog& presets_;
  Metrics& metrics_;
  Authenticator& auth_;
  const ServerConfig& config_;
  std::unique_ptr<httplib::Server> http_;
  std::atomic<bool> stopping_{false};
};

}  // namespace orbitlab::server
