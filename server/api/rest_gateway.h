#pragma once
// RestGateway: serves RestHandler (rest_handler.h: the routes, admission, errors, SSE, static
// files) over HTTP/1.1, event-driven with Boost.Beast on Asio. What lives here is the transport
// only: listening (port 0, TLS, the accept backlog), reading requests into HttpRequest and
// writing answers (whole or streamed) back, connection caps, deadlines, request metrics, and the
// errors decided before a request is complete (400 malformed, 408, 413, 431, 503 over the cap).
//
// Why event-driven (#14 items 2, 3, 8): a thread per connection let ~64 idle or slow sockets take
// the API away. Here sockets cost no thread: two I/O threads carry every connection, and only a
// complete request or a stream pull takes one of `--http-threads` handler threads (the handler
// may block on the store). So:
//  - a connection waits for its request at most --http-idle-timeout-s, then its head must arrive
//    within --http-header-timeout-s and its body within --http-body-timeout-s (408 otherwise);
//  - one remote address holds at most --max-connections-per-client connections, all together at
//    most --max-connections (the next one gets 503 and is closed);
//  - a streamed body (SSE) is pulled only when the client has taken the previous piece, so a
//    client that stops reading holds one piece, and is disconnected after --http-send-timeout-s
//    without progress;
//  - keep-alive connections serve any number of requests, pipelined requests are answered in
//    order, and a malformed frame (two different Content-Length values, a negative one, both
//    Content-Length and chunked) is answered 400 and the connection closed.

#include <memory>
#include <string>

#include "server/auth/access_tokens.h"
#include "server/config.h"
#include "server/jobs/job_manager.h"
#include "server/presets.h"
#include "server/util/metrics.h"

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
  // Stops accepting, ends open streams and connections; serve() returns. Safe from any thread.
  void stop();

  struct Front;  // rest_gateway.cpp

 private:
  std::unique_ptr<Front> front_;
};

}  // namespace orbitlab::server
