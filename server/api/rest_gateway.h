#pragma once
// RestGateway: the REST routes of the README on cpp-httplib, mapping JSON bodies to the same
// protobuf messages as gRPC, plus the SSE event stream, health, metrics and the dashboard's
// static files. Errors are JSON bodies {"error": {code, status, message, fields}}.
// SSE streams each hold one HTTP thread and read through a JobWatch cursor, so a slow reader
// never holds up a worker.

#include <atomic>
#include <memory>
#include <string>

#include "server/config.h"
#include "server/jobs/job_manager.h"
#include "server/presets.h"
#include "server/util/metrics.h"

namespace httplib {
class Server;
}

namespace orbitlab::server {

class RestGateway {
 public:
  RestGateway(JobManager& manager, const PresetCatalog& presets, Metrics& metrics,
              const ServerConfig& config);
  ~RestGateway();
  // Binds the listening socket; returns the port (the chosen one for port 0). Throws on failure.
  int bind(const std::string& host, int port);
  // Serves until stop(); blocking.
  void serve();
  void stop();

 private:
  void install_routes();
  JobManager& manager_;
  const PresetCatalog& presets_;
  Metrics& metrics_;
  const ServerConfig& config_;
  std::unique_ptr<httplib::Server> http_;
  std::atomic<bool> stopping_{false};
};

}  // namespace orbitlab::server
