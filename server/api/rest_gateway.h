#pragma once
// RestGateway: serves RestHandler (rest_handler.h: the routes, admission, errors, SSE, static
// files) over HTTP/1.1 with cpp-httplib. What lives here is the transport only: listening
// (port 0, TLS, the accept backlog), turning httplib's requests into HttpRequest and answers
// (whole or streamed) back, request metrics, and the errors httplib decides itself (413, 400).
// SSE streams each hold one HTTP thread and read through a JobWatch cursor, so a slow reader
// never holds up a worker.

#include <memory>
#include <string>

#include "server/auth/access_tokens.h"
#include "server/config.h"
#include "server/jobs/job_manager.h"
#include "server/presets.h"
#include "server/util/metrics.h"

namespace httplib {
class Server;
}

namespace orbitlab::server {

class RestHandler;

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
  void install_adapter();
  Metrics& metrics_;
  std::unique_ptr<RestHandler> handler_;
  std::unique_ptr<httplib::Server> http_;
};

}  // namespace orbitlab::server
