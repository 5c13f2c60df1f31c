#include "server/api/rest_gateway.h"

#include <httplib.h>
#include <netinet/in.h>
#include <spdlog/spdlog.h>
#include <sys/socket.h>

#include <chrono>
#include <stdexcept>

#include "server/api/rest_handler.h"

namespace orbitlab::server {

namespace {

thread_local std::chrono::steady_clock::time_point request_start;

HttpRequest request_of(const httplib::Request& req) {
  HttpRequest request;
  request.method = req.method;
  request.path = req.path;
  request.query.insert(req.params.begin(), req.params.end());
  request.headers.insert(req.headers.begin(), req.headers.end());
  request.body = req.body;
  return request;
}

void write_response(HttpResponse&& response, httplib::Response& res) {
  res.status = response.status;
  for (const auto& [name, value] : response.headers) res.set_header(name, value);
  if (!response.producer) {
    res.set_content(std::move(response.body), response.content_type.c_str());
    return;
  }
  res.set_chunked_content_provider(
      response.content_type, [producer = std::move(response.producer)](std::size_t, httplib::DataSink& sink) {
        std::string piece;
        const bool more = producer(piece);
        if (!piece.empty() && !sink.write(piece.data(), piece.size())) return false;
        if (!more) sink.done();
        return true;
      });
}

// Debian's cpp-httplib 0.11 is compiled with an accept backlog of 5: a burst of connections
// (dozens of watchers and scripts at once) overflows it and the extra clients wait a second
// for a SYN retry. listen() again on the bound socket raises the backlog; the socket is found
// among the process's descriptors by its port.
void widen_accept_backlog(int port) {
  for (int fd = 3; fd < 4096; ++fd) {
    int listening = 0;
    socklen_t length = sizeof listening;
    if (::getsockopt(fd, SOL_SOCKET, SO_ACCEPTCONN, &listening, &length) != 0 || !listening) continue;
    sockaddr_storage address{};
    socklen_t size = sizeof address;
    if (::getsockname(fd, reinterpret_cast<sockaddr*>(&address), &size) != 0) continue;
    const int bound = address.ss_family == AF_INET    ? ntohs(reinterpret_cast<sockaddr_in*>(&address)->sin_port)
                      : address.ss_family == AF_INET6 ? ntohs(reinterpret_cast<sockaddr_in6*>(&address)->sin6_port)
                                                      : -1;
    if (bound == port) ::listen(fd, 1024);
  }
}

}  // namespace

RestGateway::RestGateway(JobManager& manager, const PresetCatalog& presets, Metrics& metrics,
                         Authenticator& auth, const ServerConfig& config)
    : metrics_(metrics),
      handler_(std::make_unique<RestHandler>(manager, presets, metrics, auth, config)),
      http_(config.tls_cert_file.empty()
                ? std::make_unique<httplib::Server>()
                : std::make_unique<httplib::SSLServer>(config.tls_cert_file.c_str(), config.tls_key_file.c_str())) {
  if (!http_->is_valid()) {
    throw std::runtime_error("cannot serve HTTPS with " + config.tls_cert_file.string() + " and " +
                             config.tls_key_file.string() + " (not a matching PEM certificate and key)");
  }
  metrics_.describe("orbitlab_http_requests_total", Metrics::Type::kCounter,
                    "HTTP requests, by method, route and status code.");
  metrics_.describe_histogram("orbitlab_http_request_seconds",
                              "HTTP request latency (SSE: whole stream), by route.",
                              kRequestLatencyBuckets);
  // SSE streams hold a thread each; dozens of watchers must not starve the API.
  http_->new_task_queue = [] { return new httplib::ThreadPool(64); };
  http_->set_payload_max_length(config.max_body_bytes);
  // A response's last segment goes out at once: with Nagle on, every request after the first on
  // a kept-alive connection waited ~40 ms for the client's delayed ACK (#14 item 4). Set on the
  // listening socket; accepted sockets inherit it.
  http_->set_tcp_nodelay(true);
  install_adapter();
}

RestGateway::~RestGateway() = default;

int RestGateway::bind(const std::string& host, int port) {
  const int bound = port == 0 ? http_->bind_to_any_port(host) : (http_->bind_to_port(host, port) ? port : -1);
  if (bound <= 0) {
    throw std::runtime_error("cannot listen for HTTP on " + host + ":" + std::to_string(port));
  }
  widen_accept_backlog(bound);
  return bound;
}

void RestGateway::serve() { http_->listen_after_bind(); }

void RestGateway::stop() {
  handler_->stop();
  http_->stop();
}

// Every request goes to the handler; what stays here is cpp-httplib's own behaviour.
void RestGateway::install_adapter() {
  httplib::Server& s = *http_;
  const auto serve = [this](const httplib::Request& req, httplib::Response& res) {
    write_response(handler_->handle(request_of(req)), res);
  };
  s.set_pre_routing_handler([this](const httplib::Request& req, httplib::Response& res) {
    request_start = std::chrono::steady_clock::now();
    // cpp-httplib 0.11 answers 400 to a POST without Content-Length before routing, and
    // `curl -X POST .../JOB:cancel` sends none: such a request has no body, so it is served here.
    if (req.method == "POST" && !req.has_header("Content-Length") && !req.has_header("Transfer-Encoding")) {
      write_response(handler_->handle(request_of(req)), res);
      return httplib::Server::HandlerResponse::Handled;
    }
    return httplib::Server::HandlerResponse::Unhandled;
  });
  s.set_logger([this](const httplib::Request& req, const httplib::Response& res) {
    const std::string route = route_label(req.path);
    metrics_.increment("orbitlab_http_requests_total",
                       {{"method", req.method}, {"route", route}, {"code", std::to_string(res.status)}});
    metrics_.observe("orbitlab_http_request_seconds", {{"route", route}},
                     std::chrono::duration<double>(std::chrono::steady_clock::now() - request_start).count());
  });
  // Statuses cpp-httplib decides before the handler (413, 400 on a malformed request).
  s.set_error_handler([](const httplib::Request& req, httplib::Response& res) {
    if (!res.body.empty()) return;
    HttpResponse error = res.status == 413   ? error_response(413, "INVALID_ARGUMENT", "request body too large")
                         : res.status == 404 ? error_response(404, "NOT_FOUND", "no route " + req.method + " " + req.path)
                                             : error_response(res.status, "ERROR", "HTTP " + std::to_string(res.status));
    res.set_content(std::move(error.body), error.content_type.c_str());
  });
  s.set_exception_handler([](const httplib::Request&, httplib::Response& res, std::exception_ptr ep) {
    std::string what = "unexpected error";
    try {
      std::rethrow_exception(ep);
    } catch (const std::exception& e) {
      what = e.what();
    } catch (...) {
    }
    HttpResponse error = error_response(500, "INTERNAL", what);
    res.status = 500;
    res.set_content(std::move(error.body), error.content_type.c_str());
  });
  s.Get(".*", serve);
  s.Post(".*", serve);
  s.Put(".*", serve);
  s.Patch(".*", serve);
  s.Delete(".*", serve);
  s.Options(".*", serve);
}

}  // namespace orbitlab::server
