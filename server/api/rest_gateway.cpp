#include "server/api/rest_gateway.h"

#include <httplib.h>
#include <netinet/in.h>
#include <spdlog/spdlog.h>
#include <sys/socket.h>

#include <charconv>
#include <cmath>
#include <chrono>
#include <regex>
#include <stdexcept>

#include <nlohmann/json.hpp>

#include "server/api/json_mapping.h"
#include "server/api/result_export.h"
#include "server/jobs/job_watch.h"

namespace orbitlab::server {

namespace {

using nlohmann::json;

constexpr const char* kJsonType = "application/json";
constexpr const char* kProtobufType = "application/x-protobuf";

struct HttpError {
  int status;
  const char* code;
};

HttpError http_error(JobError::Code code) {
  switch (code) {
    case JobError::Code::kInvalidArgument: return {400, "INVALID_ARGUMENT"};
    case JobError::Code::kNotFound: return {404, "NOT_FOUND"};
    case JobError::Code::kQueueFull: return {429, "RESOURCE_EXHAUSTED"};
    case JobError::Code::kFailedPrecondition: return {409, "FAILED_PRECONDITION"};
    case JobError::Code::kUnavailable: return {503, "UNAVAILABLE"};
  }
  return {500, "INTERNAL"};
}

void send_error(httplib::Response& res, int status, const std::string& code,
                const std::string& message, const json& fields = json::array()) {
  json body = {{"error", {{"code", status}, {"status", code}, {"message", message}}}};
  if (!fields.empty()) body["error"]["fields"] = fields;
  res.status = status;
  // Messages quote request paths, which may be any bytes: invalid UTF-8 is replaced, not thrown
  // (a throw here escaped httplib's error handler and ended the process; found by the fuzzer).
  res.set_content(body.dump(-1, ' ', false, json::error_handler_t::replace), kJsonType);
}

void send_job_error(httplib::Response& res, const JobError& e) {
  const HttpError h = http_error(e.code());
  json fields = json::array();
  for (const auto& f : e.fields()) fields.push_back({{"path", f.path}, {"message", f.message}});
  if (e.code() == JobError::Code::kQueueFull) res.set_header("Retry-After", "1");
  send_error(res, h.status, h.code, e.what(), fields);
}

void send_message(httplib::Response& res, int status, const google::protobuf::Message& message) {
  res.status = status;
  res.set_content(to_json(message), kJsonType);
}

// Runs a handler, turning JobError and unexpected exceptions into error bodies.
template <class F>
void guarded(httplib::Response& res, F&& body) {
  try {
    body();
  } catch (const JobError& e) {
    send_job_error(res, e);
  } catch (const std::exception& e) {
    spdlog::error("http handler: {}", e.what());
    send_error(res, 500, "INTERNAL", e.what());
  }
}

// Accepts "QUEUED" or "JOB_STATE_QUEUED".
std::optional<v1::JobState> parse_state(const std::string& text) {
  v1::JobState state;
  if (v1::JobState_Parse(text, &state)) return state;
  if (v1::JobState_Parse("JOB_STATE_" + text, &state)) return state;
  return std::nullopt;
}

// Route label for metrics: one per route, whatever the ids and names in the path, and one for
// every path no route serves, so that no client can make the series grow.
std::string route_of(const std::string& path) {
  static const std::vector<std::pair<std::regex, std::string>> routes = {
      {std::regex("^/v1/jobs$"), "/v1/jobs"},
      {std::regex("^/v1/jobs/[^/:]+$"), "/v1/jobs/{id}"},
      {std::regex("^/v1/jobs/[^/:]+:cancel$"), "/v1/jobs/{id}:cancel"},
      {std::regex("^/v1/jobs/[^/:]+/result$"), "/v1/jobs/{id}/result"},
      {std::regex("^/v1/jobs/[^/:]+/events$"), "/v1/jobs/{id}/events"},
      {std::regex("^/v1/presets$"), "/v1/presets"},
      {std::regex("^/v1/presets/[^/]+$"), "/v1/presets/{name}"},
      {std::regex("^/(v1/whoami|healthz|readyz|metrics)$"), ""},
  };
  for (const auto& [pattern, label] : routes) {
    if (std::regex_match(path, pattern)) return label.empty() ? path : label;
  }
  return path.rfind("/v1/", 0) == 0 ? "unmatched" : "static";
}

thread_local std::chrono::steady_clock::time_point request_start;

}  // namespace

RestGateway::RestGateway(JobManager& manager, const PresetCatalog& presets, Metrics& metrics,
                         Authenticator& auth, const ServerConfig& config)
    : manager_(manager),
      presets_(presets),
      metrics_(metrics),
      auth_(auth),
      config_(config),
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
  http_->set_payload_max_length(config_.max_body_bytes);
  install_routes();
}

RestGateway::~RestGateway() = default;

namespace {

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
  stopping_ = true;
  http_->stop();
}

std::optional<Caller> RestGateway::admit(const httplib::Request& req, httplib::Response& res, bool query_token) {
  Authenticator::Admission a;
  if (req.has_header("Authorization")) {
    a = auth_.admit_authorization(req.get_header_value("Authorization"));
  } else if (query_token && req.has_param("access_token")) {
    a = auth_.admit(req.get_param_value("access_token"));
  } else {
    a = auth_.admit(std::nullopt);
  }
  switch (a.outcome) {
    case Authenticator::Outcome::kAdmitted:
      return a.caller;
    case Authenticator::Outcome::kRateLimited:
      metrics_.increment("orbitlab_rate_limited_total", {{"transport", "http"}});
      res.set_header("Retry-After", std::to_string(static_cast<int>(std::ceil(a.retry_after_s))));
      send_error(res, 429, "RESOURCE_EXHAUSTED", a.message);
      return std::nullopt;
    case Authenticator::Outcome::kUnauthenticated:
      break;
  }
  res.set_header("WWW-Authenticate", "Bearer realm=\"orbitlab\"");
  send_error(res, 401, "UNAUTHENTICATED", a.message);
  return std::nullopt;
}

void RestGateway::install_routes() {
  httplib::Server& s = *http_;

  static const std::regex cancel_path(R"(^/v1/jobs/([^/:]+):cancel$)");
  s.set_pre_routing_handler([this](const httplib::Request& req, httplib::Response& res) {
    request_start = std::chrono::steady_clock::now();
    // cpp-httplib 0.11 answers 400 to a POST without Content-Length before routing, and
    // `curl -X POST .../JOB:cancel` sends none. Cancel needs no body, so it is served here.
    std::smatch match;
    if (req.method == "POST" && !req.has_header("Content-Length") &&
        !req.has_header("Transfer-Encoding") && std::regex_match(req.path, match, cancel_path)) {
      if (const auto caller = admit(req, res)) {
        guarded(res, [&] { send_message(res, 200, manager_.cancel(match[1], *caller)); });
      }
      return httplib::Server::HandlerResponse::Handled;
    }
    return httplib::Server::HandlerResponse::Unhandled;
  });
  s.set_logger([this](const httplib::Request& req, const httplib::Response& res) {
    const std::string route = route_of(req.path);
    metrics_.increment("orbitlab_http_requests_total",
                       {{"method", req.method}, {"route", route}, {"code", std::to_string(res.status)}});
    metrics_.observe("orbitlab_http_request_seconds", {{"route", route}},
                     std::chrono::duration<double>(std::chrono::steady_clock::now() - request_start).count());
  });
  s.set_error_handler([](const httplib::Request& req, httplib::Response& res) {
    if (!res.body.empty()) return;
    if (res.status == 413) {
      send_error(res, 413, "INVALID_ARGUMENT", "request body too large");
    } else if (res.status == 404) {
      send_error(res, 404, "NOT_FOUND", "no route " + req.method + " " + req.path);
    } else {
      send_error(res, res.status, "ERROR", "HTTP " + std::to_string(res.status));
    }
  });
  s.set_exception_handler([](const httplib::Request&, httplib::Response& res, std::exception_ptr ep) {
    std::string what = "unexpected error";
    try {
      std::rethrow_exception(ep);
    } catch (const std::exception& e) {
      what = e.what();
    } catch (...) {
    }
    send_error(res, 500, "INTERNAL", what);
  });

  s.Post("/v1/jobs", [this](const httplib::Request& req, httplib::Response& res) {
    const auto caller = admit(req, res);
    if (!caller) return;
    guarded(res, [&] {
      v1::JobSpec spec;
      JsonError error;
      if (!from_json(req.body, spec, error)) {
        json fields = json::array();
        if (!error.path.empty()) fields.push_back({{"path", error.path}, {"message", error.message}});
        send_error(res, 400, "INVALID_ARGUMENT", error.text(), fields);
        return;
      }
      const v1::Job job = manager_.submit(spec, *caller);
      res.set_header("Location", "/v1/jobs/" + job.id());
      send_message(res, 201, job);
    });
  });

  s.Get("/v1/jobs", [this](const httplib::Request& req, httplib::Response& res) {
    const auto caller = admit(req, res);
    if (!caller) return;
    guarded(res, [&] {
      v1::JobState state = v1::JOB_STATE_UNSPECIFIED;
      if (req.has_param("state") && !req.get_param_value("state").empty()) {
        const auto parsed = parse_state(req.get_param_value("state"));
        if (!parsed) {
          send_error(res, 400, "INVALID_ARGUMENT",
                     "state: unknown job state \"" + req.get_param_value("state") + "\"");
          return;
        }
        state = *parsed;
      }
      int page_size = 0;
      if (req.has_param("page_size")) {
        const std::string text = req.get_param_value("page_size");
        const auto [end, ec] = std::from_chars(text.data(), text.data() + text.size(), page_size);
        if (ec != std::errc() || end != text.data() + text.size() || page_size < 0) {
          send_error(res, 400, "INVALID_ARGUMENT", "page_size: expected a non-negative integer");
          return;
        }
      }
      JobPage page = manager_.list(state, page_size, req.get_param_value("page_token"), *caller);
      v1::ListJobsResponse response;
      for (auto& job : page.jobs) *response.add_jobs() = std::move(job);
      response.set_next_page_token(page.next_page_token);
      send_message(res, 200, response);
    });
  });

  s.Get(R"(/v1/jobs/([^/:]+))", [this](const httplib::Request& req, httplib::Response& res) {
    if (const auto caller = admit(req, res)) {
      guarded(res, [&] { send_message(res, 200, manager_.get(req.matches[1], *caller)); });
    }
  });

  s.Post(R"(/v1/jobs/([^/:]+):cancel)", [this](const httplib::Request& req, httplib::Response& res) {
    if (const auto caller = admit(req, res)) {
      guarded(res, [&] { send_message(res, 200, manager_.cancel(req.matches[1], *caller)); });
    }
  });

  s.Get(R"(/v1/jobs/([^/:]+)/result)", [this](const httplib::Request& req, httplib::Response& res) {
    const auto caller = admit(req, res, true);
    if (!caller) return;
    guarded(res, [&] {
      const std::string format = req.has_param("format") ? req.get_param_value("format") : "";
      const bool wants_protobuf = req.get_header_value("Accept").find(kProtobufType) != std::string::npos;
      if (!format.empty() && format != "json" && format != "csv" && format != "protobuf" &&
          format != "oem" && format != "aem") {
        send_error(res, 400, "INVALID_ARGUMENT", "format: expected json, csv, oem, aem or protobuf");
        return;
      }
      const v1::Result result = manager_.result(req.matches[1], *caller);
      if (format == "csv" || format == "oem" || format == "aem") {
        const TextExport text = export_result(format, manager_.get(req.matches[1], *caller), result);
        res.set_header("Content-Disposition", "attachment; filename=\"" + text.filename + "\"");
        res.set_content(text.content, text.content_type);
      } else if (format == "protobuf" || (format.empty() && wants_protobuf)) {
        std::string bytes;
        result.SerializeToString(&bytes);
        res.set_content(bytes, kProtobufType);
      } else {
        send_message(res, 200, result);
      }
    });
  });

  s.Get(R"(/v1/jobs/([^/:]+)/events)", [this](const httplib::Request& req, httplib::Response& res) {
    const auto caller = admit(req, res, true);
    if (!caller) return;
    guarded(res, [&] {
      auto watch = std::make_shared<JobWatch>(manager_, req.matches[1], *caller);
      watch->set_max_lag(config_.watch_max_lag_samples);
      res.set_header("Cache-Control", "no-cache");
      res.set_header("X-Accel-Buffering", "no");
      res.set_chunked_content_provider(
          "text/event-stream", [this, watch](std::size_t, httplib::DataSink& sink) {
            // Blocks for at most one second, then sends a keep-alive comment, so that
            // a client that left is noticed and shutdown is never held up.
            if (stopping_ || watch->finished()) {
              sink.done();
              return true;
            }
            std::string chunk;
            if (auto event = watch->next(std::chrono::milliseconds(1000))) {
              const char* type = event->has_status() ? "status" : "samples";
              chunk = "id: " + std::to_string(event->sequence()) + "\nevent: " + type +
                      "\ndata: " + to_json(*event) + "\n\n";
            } else {
              chunk = ": keep-alive\n\n";
            }
            if (!sink.write(chunk.data(), chunk.size())) return false;
            if (watch->finished()) sink.done();
            return true;
          });
    });
  });

  s.Get("/v1/presets", [this](const httplib::Request& req, httplib::Response& res) {
    if (!admit(req, res)) return;
    v1::ListPresetsResponse response;
    for (const auto& p : presets_.all()) *response.add_presets() = p;
    send_message(res, 200, response);
  });

  s.Get(R"(/v1/presets/([^/]+))", [this](const httplib::Request& req, httplib::Response& res) {
    if (!admit(req, res)) return;
    const std::string name = req.matches[1];
    for (const auto& p : presets_.all()) {
      if (p.name() == name) {
        send_message(res, 200, p);
        return;
      }
    }
    send_error(res, 404, "NOT_FOUND", "no preset \"" + name + "\" (GET /v1/presets lists them)");
  });

  // Who the presented token (or none) stands for: the dashboard shows it beside the token box.
  s.Get("/v1/whoami", [this](const httplib::Request& req, httplib::Response& res) {
    const auto caller = admit(req, res);
    if (!caller) return;
    res.set_content(json{{"tenant", caller->tenant},
                         {"admin", caller->admin},
                         {"tokens_required", auth_.tokens_enabled()}}
                        .dump(-1, ' ', false, json::error_handler_t::replace),
                    kJsonType);
  });

  s.Get("/healthz", [](const httplib::Request&, httplib::Response& res) {
    res.set_content(R"({"status":"ok"})", kJsonType);
  });
  s.Get("/readyz", [this](const httplib::Request&, httplib::Response& res) {
    const bool ready = manager_.accepting() && !stopping_;
    res.status = ready ? 200 : 503;
    res.set_content(json{{"status", ready ? "ready" : "not ready"},
                         {"queue_depth", manager_.queue_depth()},
                         {"workers", manager_.worker_count()},
                         {"busy_workers", manager_.busy_workers()}}
                        .dump(-1, ' ', false, json::error_handler_t::replace),
                    kJsonType);
  });
  s.Get("/metrics", [this](const httplib::Request& req, httplib::Response& res) {
    const auto caller = admit(req, res);
    if (!caller) return;
    if (!caller->admin) {
      send_error(res, 403, "PERMISSION_DENIED", "/metrics is for operators (an admin token)");
      return;
    }
    res.set_content(metrics_.render(), "text/plain; version=0.0.4");
  });

  if (!config_.web_root.empty()) {
    if (!s.set_mount_point("/", config_.web_root.string())) {
      spdlog::warn("dashboard directory {} does not exist; / will answer 404",
                   config_.web_root.string());
    }
  }
}

}  // namespace orbitlab::server
