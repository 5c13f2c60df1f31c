#include "server/api/rest_handler.h"

#include <arpa/inet.h>
#include <spdlog/spdlog.h>

#include <algorithm>
#include <cctype>
#include <charconv>
#include <cmath>
#include <chrono>
#include <filesystem>
#include <fstream>
#include <regex>
#include <sstream>

#include <nlohmann/json.hpp>

#include "server/api/http_compression.h"
#include "server/api/json_mapping.h"
#include "server/api/sample_json.h"
#include "server/api/result_export.h"
#include "server/api/openapi_document.h"
#include "server/api/rest_routes.h"
#include "server/jobs/job_kinds.h"
#include "server/jobs/job_watch.h"

namespace orbitlab::server {

namespace {

using nlohmann::json;

constexpr const char* kJsonType = "application/json";
constexpr const char* kProtobufType = "application/x-protobuf";
// Marks the result of a job that failed or was cancelled while it ran (Result.partial in the
// body too, where the format has a place for it).
constexpr const char* kPartialHeader = "Orbitlab-Result";

// Bodies quote request paths, which may be any bytes: invalid UTF-8 is replaced, not thrown
// (a throw here once escaped to the transport and ended the process; found by the fuzzer).
std::string dump(const json& value) { return value.dump(-1, ' ', false, json::error_handler_t::replace); }

HttpResponse json_response(int status, std::string body) {
  HttpResponse res;
  res.status = status;
  res.content_type = kJsonType;
  res.body = std::move(body);
  return res;
}

HttpResponse message_response(int status, const google::protobuf::Message& message) {
  return json_response(status, to_json(message));
}

HttpResponse job_error_response(const JobError& e) {
  struct Mapped {
    int status;
    const char* code;
  };
  Mapped m{500, "INTERNAL"};
  switch (e.code()) {
    case JobError::Code::kInvalidArgument: m = {400, "INVALID_ARGUMENT"}; break;
    case JobError::Code::kNotFound: m = {404, "NOT_FOUND"}; break;
    case JobError::Code::kQueueFull: m = {429, "RESOURCE_EXHAUSTED"}; break;
    case JobError::Code::kFailedPrecondition: m = {409, "FAILED_PRECONDITION"}; break;
    case JobError::Code::kUnavailable: m = {503, "UNAVAILABLE"}; break;
  }
  std::vector<std::pair<std::string, std::string>> fields;
  for (const auto& f : e.fields()) fields.emplace_back(f.path, f.message);
  HttpResponse res = error_response(m.status, m.code, e.what(), fields);
  if (e.code() == JobError::Code::kQueueFull) res.headers.emplace("Retry-After", "1");
  return res;
}

// Accepts "QUEUED" or "JOB_STATE_QUEUED".
std::optional<v1::JobState> parse_state(const std::string& text) {
  v1::JobState state;
  if (v1::JobState_Parse(text, &state)) return state;
  if (v1::JobState_Parse("JOB_STATE_" + text, &state)) return state;
  return std::nullopt;
}

int hex_digit(char c) {
  if (c >= '0' && c <= '9') return c - '0';
  if (c >= 'a' && c <= 'f') return c - 'a' + 10;
  if (c >= 'A' && c <= 'F') return c - 'A' + 10;
  return -1;
}

// Percent-decoding; `plus_is_space` for query components (application/x-www-form-urlencoded).
std::string decode(std::string_view text, bool plus_is_space) {
  std::string out;
  out.reserve(text.size());
  for (std::size_t k = 0; k < text.size(); ++k) {
    const char c = text[k];
    if (c == '%' && k + 2 < text.size() && hex_digit(text[k + 1]) >= 0 && hex_digit(text[k + 2]) >= 0) {
      out.push_back(static_cast<char>(hex_digit(text[k + 1]) * 16 + hex_digit(text[k + 2])));
      k += 2;
    } else if (c == '+' && plus_is_space) {
      out.push_back(' ');
    } else {
      out.push_back(c);
    }
  }
  return out;
}

const char* content_type_of(const std::filesystem::path& file) {
  static const std::map<std::string, const char*> types = {
      {".html", "text/html"},        {".js", "text/javascript"},  {".mjs", "text/javascript"},
      {".css", "text/css"},          {".json", kJsonType},         {".svg", "image/svg+xml"},
      {".png", "image/png"},         {".ico", "image/x-icon"},     {".txt", "text/plain"},
      {".map", kJsonType},           {".woff2", "font/woff2"},     {".wasm", "application/wasm"},
      {".jpg", "image/jpeg"},        {".xml", "application/xml"},  // CesiumJS's imagery tiles and their index
  };
  const auto it = types.find(file.extension().string());
  return it == types.end() ? "application/octet-stream" : it->second;
}

}  // namespace

bool CaseInsensitiveLess::operator()(std::string_view a, std::string_view b) const {
  return std::lexicographical_compare(a.begin(), a.end(), b.begin(), b.end(), [](unsigned char x, unsigned char y) {
    return std::tolower(x) < std::tolower(y);
  });
}

HttpRequest HttpRequest::from_target(std::string method, std::string_view target) {
  HttpRequest request;
  request.method = std::move(method);
  const std::size_t question = target.find('?');
  request.path = decode(target.substr(0, question), false);
  if (question == std::string_view::npos) return request;
  std::string_view query = target.substr(question + 1);
  while (!query.empty()) {
    const std::size_t amp = query.find('&');
    const std::string_view pair = query.substr(0, amp);
    if (!pair.empty()) {
      const std::size_t eq = pair.find('=');
      request.query.emplace(decode(pair.substr(0, eq), true),
                            eq == std::string_view::npos ? "" : decode(pair.substr(eq + 1), true));
    }
    if (amp == std::string_view::npos) break;
    query.remove_prefix(amp + 1);
  }
  return request;
}

std::string HttpRequest::header(std::string_view name) const {
  const auto it = headers.find(name);
  return it == headers.end() ? std::string() : it->second;
}

std::optional<std::string> HttpRequest::param(std::string_view name) const {
  const auto it = query.find(std::string(name));
  if (it == query.end()) return std::nullopt;
  return it->second;
}

std::string HttpResponse::header(std::string_view name) const {
  const auto it = headers.find(name);
  return it == headers.end() ? std::string() : it->second;
}

HttpResponse error_response(int status, const std::string& code, const std::string& message,
                            const std::vector<std::pair<std::string, std::string>>& fields) {
  json body = {{"error", {{"code", status}, {"status", code}, {"message", message}}}};
  if (!fields.empty()) {
    json list = json::array();
    for (const auto& [path, text] : fields) list.push_back({{"path", path}, {"message", text}});
    body["error"]["fields"] = list;
  }
  return json_response(status, dump(body));
}

RestHandler::RestHandler(JobManager& manager, const PresetCatalog& presets, Metrics& metrics, Authenticator& auth,
                         const ServerConfig& config)
    : manager_(manager), presets_(presets), metrics_(metrics), auth_(auth), config_(config) {}

namespace {

// A state-changing request that a browser marks as coming from another site (#14 item 9): with
// no tokens every request is an operator's, and any page the user visits could submit or cancel
// jobs with a CORS-simple POST. Browsers send Sec-Fetch-Site and Origin; curl, the CLI and the
// clients send neither, so they are not affected. Only the server's own origin is allowed.
std::optional<std::string> cross_site(const HttpRequest& request) {
  if (request.method == "GET" || request.method == "HEAD") return std::nullopt;
  const std::string site = request.header("Sec-Fetch-Site");
  if (site == "cross-site" || site == "same-site") return "Sec-Fetch-Site: " + site;
  const std::string origin = request.header("Origin");
  if (origin.empty()) return std::nullopt;
  const auto scheme = origin.find("://");
  const std::string authority = scheme == std::string::npos ? "" : origin.substr(scheme + 3);
  if (authority.empty() || authority != request.header("Host")) return "Origin " + origin;
  return std::nullopt;
}

// The host name of a Host header ("[::1]:8080" -> "::1", "Example.org:80" -> "example.org").
std::string host_name(std::string_view host) {
  if (!host.empty() && host.front() == '[') {
    host = host.substr(1, host.find(']') == std::string_view::npos ? host.size() - 1 : host.find(']') - 1);
  } else if (const auto colon = host.find(':'); colon != std::string_view::npos && host.find(':', colon + 1) == std::string_view::npos) {
    host = host.substr(0, colon);
  }
  std::string name(host);
  std::transform(name.begin(), name.end(), name.begin(), [](unsigned char c) { return std::tolower(c); });
  if (!name.empty() && name.back() == '.') name.pop_back();
  return name;
}

bool is_ip_literal(const std::string& name) {
  unsigned char address[16];
  return inet_pton(AF_INET, name.c_str(), address) == 1 || inet_pton(AF_INET6, name.c_str(), address) == 1;
}

}  // namespace

// DNS rebinding (#14 item 9): a page on attacker.example whose name is made to resolve to
// 127.0.0.1 reaches this server as same-origin, with "Host: attacker.example". Only names this
// server is known by are answered: IP literals (a rebinding needs a name), localhost, the listen
// host and --allowed-hosts. A request without Host (HTTP/1.0, raw sockets) is no browser's.
bool RestHandler::host_allowed(const HttpRequest& request) const {
  if (request.path == "/healthz" || request.path == "/readyz") return true;  // probes use the pod address
  if (!request.has_header("Host")) return true;
  const std::string name = host_name(request.header("Host"));
  if (name == "localhost" || name.ends_with(".localhost") || is_ip_literal(name)) return true;
  const std::string listen_host = host_name(config_.http_listen.substr(0, config_.http_listen.rfind(':')));
  if (name == listen_host) return true;
  for (const std::string& allowed : config_.allowed_hosts) {
    const std::string pattern = host_name(allowed);
    if (pattern == "*" || pattern == name) return true;
    if (pattern.size() > 1 && pattern.front() == '.' && (name.ends_with(pattern) || name == pattern.substr(1))) return true;
  }
  return false;
}

std::optional<std::string> RestHandler::cors_origin(const HttpRequest& request) const {
  const std::string origin = request.header("Origin");
  if (origin.empty()) return std::nullopt;
  for (const std::string& allowed : config_.cors_origins) {
    if (allowed == "*" || allowed == origin) return origin;
  }
  return std::nullopt;
}

HttpResponse RestHandler::handle(const HttpRequest& request) const {
  const std::optional<std::string> origin = cors_origin(request);
  HttpResponse res = handle_admitted_origin(request, origin);
  if (origin) {
    // The origin echoed (not "*"), so that a page may send Authorization; responses differ by it.
    res.headers.emplace("Access-Control-Allow-Origin", *origin);
    res.headers.emplace("Vary", "Origin");
    res.headers.emplace("Access-Control-Expose-Headers", "ETag, Location, Content-Disposition, Retry-After, WWW-Authenticate, Orbitlab-Result");
  }
  return res;
}

HttpResponse RestHandler::handle_admitted_origin(const HttpRequest& request, const std::optional<std::string>& origin) const {
  if (!host_allowed(request)) {
    return error_response(403, "PERMISSION_DENIED",
                          "this server does not answer to Host \"" + request.header("Host") +
                              "\" (an operator adds it with --allowed-hosts)");
  }
  // A CORS preflight: what a page of an allowed origin may send.
  if (request.method == "OPTIONS" && request.has_header("Access-Control-Request-Method")) {
    if (!origin) {
      return error_response(403, "PERMISSION_DENIED",
                            "cross-origin requests from " + request.header("Origin") +
                                " are not allowed (an operator adds the origin with --cors-origin)");
    }
    HttpResponse preflight;
    preflight.status = 204;
    preflight.headers.emplace("Access-Control-Allow-Methods", "GET, HEAD, POST, DELETE, OPTIONS");
    preflight.headers.emplace("Access-Control-Allow-Headers", "Authorization, Content-Type, Accept, If-None-Match, Last-Event-ID");
    preflight.headers.emplace("Access-Control-Max-Age", "600");
    return preflight;
  }
  if (const auto from = origin ? std::nullopt : cross_site(request)) {
    return error_response(403, "PERMISSION_DENIED",
                          "state-changing requests from another site are refused (" + *from + ")");
  }
  try {
    return dispatch(request);
  } catch (const JobError& e) {
    return job_error_response(e);
  } catch (const std::exception& e) {
    spdlog::error("http handler: {}", e.what());
    return error_response(500, "INTERNAL", e.what());
  }
}

std::optional<Caller> RestHandler::admit(const HttpRequest& request, HttpResponse& refusal, bool query_token) const {
  Authenticator::Admission a;
  if (request.has_header("Authorization")) {
    a = auth_.admit_authorization(request.header("Authorization"));
  } else if (const auto token = query_token ? request.param("access_token") : std::nullopt) {
    a = auth_.admit(*token);
  } else {
    a = auth_.admit(std::nullopt);
  }
  switch (a.outcome) {
    case Authenticator::Outcome::kAdmitted:
      return a.caller;
    case Authenticator::Outcome::kRateLimited:
      metrics_.increment("orbitlab_rate_limited_total", {{"transport", "http"}});
      refusal = error_response(429, "RESOURCE_EXHAUSTED", a.message);
      refusal.headers.emplace("Retry-After", std::to_string(static_cast<int>(std::ceil(a.retry_after_s))));
      return std::nullopt;
    case Authenticator::Outcome::kUnauthenticated:
      break;
  }
  refusal = error_response(401, "UNAUTHENTICATED", a.message);
  refusal.headers.emplace("WWW-Authenticate", "Bearer realm=\"orbitlab\"");
  return std::nullopt;
}

namespace {

// The route table with each path's regex compiled once.
struct CompiledRoute {
  const RouteSpec* spec;
  std::regex pattern;
};

const std::vector<CompiledRoute>& compiled_routes() {
  static const std::vector<CompiledRoute> compiled = [] {
    std::vector<CompiledRoute> out;
    for (const RouteSpec& spec : rest_routes()) out.push_back({&spec, std::regex(route_regex(spec.path))});
    return out;
  }();
  return compiled;
}

// An enumerated query parameter (the table lists its values) with a value it does not list.
std::optional<HttpResponse> refuse_query(const RouteSpec& route, const HttpRequest& request) {
  for (const QueryParameter& parameter : route.query) {
    if (parameter.values.empty()) continue;
    const auto value = request.param(parameter.name);
    if (!value || value->empty()) continue;
    if (std::find(parameter.values.begin(), parameter.values.end(), *value) != parameter.values.end()) continue;
    std::string expected;
    for (const std::string& v : parameter.values) expected += (expected.empty() ? "" : ", ") + v;
    return error_response(400, "INVALID_ARGUMENT", parameter.name + ": expected one of " + expected,
                          {{parameter.name, "expected one of " + expected}});
  }
  return std::nullopt;
}

}  // namespace

std::string route_label(const std::string& path) {
  for (const CompiledRoute& route : compiled_routes()) {
    if (std::regex_match(path, route.pattern)) return route.spec->path;
  }
  return path.rfind("/v1/", 0) == 0 ? "unmatched" : "static";
}

HttpResponse RestHandler::dispatch(const HttpRequest& request) const {
  // HEAD is GET without the body (the transport drops it).
  const std::string method = request.method == "HEAD" ? "GET" : request.method;
  bool path_known = false;
  for (const CompiledRoute& route : compiled_routes()) {
    std::smatch match;
    if (!std::regex_match(request.path, match, route.pattern)) continue;
    path_known = true;
    if (method != route.spec->method) continue;
    const RouteAccess access = route.spec->access;
    Caller caller;
    if (access != RouteAccess::kOpen) {
      HttpResponse refusal;
      const auto admitted = admit(request, refusal, access == RouteAccess::kCallerOrQueryToken);
      if (!admitted) return refusal;
      caller = *admitted;
      if (access == RouteAccess::kAdmin && !caller.admin) {
        return error_response(403, "PERMISSION_DENIED", route.spec->path + " is for operators (an admin token)");
      }
    }
    if (auto refused = refuse_query(*route.spec, request)) return std::move(*refused);
    std::vector<std::string> parameters;
    for (std::size_t k = 1; k < match.size(); ++k) parameters.push_back(match[k]);
    return serve(route.spec->id, request, parameters, caller);
  }
  if (!path_known && method == "GET" && request.path.rfind("/v1/", 0) != 0) return static_file(request);
  return error_response(404, "NOT_FOUND", "no route " + request.method + " " + request.path);
}

HttpResponse RestHandler::serve(RouteId route, const HttpRequest& request, const std::vector<std::string>& parameters,
                                const Caller& caller) const {
  switch (route) {
    case RouteId::kSubmitJob: return submit_job(request, caller);
    case RouteId::kListJobs: return list_jobs(request, caller);
    case RouteId::kGetJob: return message_response(200, manager_.get(parameters.at(0), caller));
    case RouteId::kCancelJob: return message_response(200, manager_.cancel(parameters.at(0), caller));
    case RouteId::kDeleteJob: {
      manager_.remove(parameters.at(0), caller);
      HttpResponse res;
      res.status = 204;
      return res;
    }
    case RouteId::kJobResult: return job_result(request, parameters.at(0), caller);
    case RouteId::kJobResultHeader: return job_result_header(parameters.at(0), caller);
    case RouteId::kJobEvents: return job_events(parameters.at(0), caller);
    case RouteId::kListPresets: {
      v1::ListPresetsResponse response;
      for (const auto& p : presets_.all()) *response.add_presets() = p;
      return message_response(200, response);
    }
    case RouteId::kGetPreset: return preset(parameters.at(0));
    // Who the presented token (or none) stands for: the dashboard shows it beside the token box.
    case RouteId::kWhoami: return whoami(caller);
    case RouteId::kOpenApi: return openapi(request);
    case RouteId::kHealth: return json_response(200, R"({"status":"ok"})");
    case RouteId::kReadiness: return readiness();
    case RouteId::kMetrics: {
      HttpResponse res;
      res.content_type = "text/plain; version=0.0.4";
      res.body = metrics_.render();
      return res;
    }
  }
  return error_response(500, "INTERNAL", "route without a handler");
}

HttpResponse RestHandler::submit_job(const HttpRequest& request, const Caller& caller) const {
  v1::JobSpec spec;
  JsonError error;
  if (!from_json(request.body, spec, error)) {
    std::vector<std::pair<std::string, std::string>> fields;
    if (!error.path.empty()) fields.emplace_back(error.path, error.message);
    return error_response(400, "INVALID_ARGUMENT", error.text(), fields);
  }
  const v1::Job job = manager_.submit(spec, caller);
  HttpResponse res = message_response(201, job);
  res.headers.emplace("Location", "/v1/jobs/" + job.id());
  return res;
}

HttpResponse RestHandler::list_jobs(const HttpRequest& request, const Caller& caller) const {
  v1::JobState state = v1::JOB_STATE_UNSPECIFIED;
  if (const auto text = request.param("state"); text && !text->empty()) {
    const auto parsed = parse_state(*text);
    if (!parsed) return error_response(400, "INVALID_ARGUMENT", "state: unknown job state \"" + *text + "\"");
    state = *parsed;
  }
  int page_size = 0;
  if (const auto text = request.param("page_size")) {
    const auto [end, ec] = std::from_chars(text->data(), text->data() + text->size(), page_size);
    if (ec != std::errc() || end != text->data() + text->size() || page_size < 0) {
      return error_response(400, "INVALID_ARGUMENT", "page_size: expected a non-negative integer");
    }
  }
  JobFilter filter;
  filter.state = state;
  filter.kind = request.param("kind").value_or("");
  filter.name_prefix = request.param("name").value_or("");
  JobPage page = manager_.list(filter, page_size, request.param("page_token").value_or(""), caller);
  v1::ListJobsResponse response;
  for (auto& job : page.jobs) *response.add_jobs() = std::move(job);
  response.set_next_page_token(page.next_page_token);
  return message_response(200, response);
}

namespace {

// A stored result written page by page (#14 item 1): the part before the samples, each sample
// as `row` writes it (after `separator` from the second on), the part after. The samples are
// read from the store a page at a time, so a request holds one page whatever the result's size.
class ResultStream {
 public:
  using Row = std::function<void(std::string&, const v1::Sample&)>;
  ResultStream(JobManager& manager, std::string id, v1::Result header, std::string before, std::string after,
               Row row, std::string separator)
      : manager_(manager),
        id_(std::move(id)),
        before_(std::move(before)),
        after_(std::move(after)),
        row_(std::move(row)),
        separator_(std::move(separator)) {
    inline_.Swap(header.mutable_samples());  // a schema-1 result's samples, after any chunks
  }

  // Keeps every stride-th sample and the last of `total` (#14 item 12, ?max_points=): at most
  // max_points samples, evenly spaced in index, both ends kept.
  void decimate(std::size_t total, std::size_t max_points) {
    if (max_points < 2 || total <= max_points) return;
    stride_ = (total - 1 + max_points - 2) / (max_points - 1);
    last_ = total - 1;
  }

  bool pull(std::string& out) {
    constexpr std::size_t kPage = 2000;
    if (!started_) {
      started_ = true;
      out += before_;
      return true;
    }
    if (!chunks_done_) {
      const std::vector<v1::Sample> page = manager_.stored_samples(id_, next_, kPage);
      for (const auto& sample : page) emit(out, sample);
      next_ += page.size();
      if (!page.empty()) return true;
      chunks_done_ = true;
    }
    if (inline_next_ < inline_.size()) {
      for (const int end = std::min(inline_.size(), inline_next_ + static_cast<int>(kPage)); inline_next_ < end; ++inline_next_) {
        emit(out, inline_[inline_next_]);
      }
      return true;
    }
    out += after_;
    return false;
  }

 private:
  void emit(std::string& out, const v1::Sample& sample) {
    const std::size_t index = index_++;
    if (stride_ > 1 && index % stride_ != 0 && index != last_) return;
    if (!first_) out += separator_;
    first_ = false;
    row_(out, sample);
  }

  JobManager& manager_;
  std::string id_;
  std::string before_;
  std::string after_;
  Row row_;
  std::string separator_;
  google::protobuf::RepeatedPtrField<v1::Sample> inline_;
  bool started_ = false;
  bool chunks_done_ = false;
  bool first_ = true;
  std::size_t next_ = 0;
  int inline_next_ = 0;
  std::size_t index_ = 0;   // of the next sample, chunks and inline ones together
  std::size_t stride_ = 1;
  std::size_t last_ = 0;
};

// A sample as one element of Result.samples (field 4) in protobuf's wire format: what
// Result::SerializeToString writes for it, so that the streamed bytes equal the message's.
void append_sample_protobuf(std::string& out, const v1::Sample& sample) {
  out += static_cast<char>((4 << 3) | 2);
  for (std::uint64_t size = sample.ByteSizeLong();; size >>= 7) {
    if (size < 0x80) {
      out += static_cast<char>(size);
      break;
    }
    out += static_cast<char>((size & 0x7F) | 0x80);
  }
  sample.AppendToString(&out);
}

// Conditional GET (#14 item 12): finished results never change and the dashboard's files change
// only with the build, so a client revalidates with If-None-Match and gets 304 without a body.
// A tag's gzip variant ("t-gz", set by the transport) matches it too.
bool matches_if_none_match(const HttpRequest& request, const std::string& tag) {
  const std::string header = request.header("If-None-Match");
  if (header.empty()) return false;
  if (header.find('*') != std::string::npos) return true;
  const std::string gz = tag.substr(0, tag.size() - 1) + "-gz\"";
  return header.find(tag) != std::string::npos || header.find(gz) != std::string::npos;
}

HttpResponse not_modified(const std::string& tag, const std::string& cache_control) {
  HttpResponse res;
  res.status = 304;
  res.headers.emplace("ETag", tag);
  res.headers.emplace("Cache-Control", cache_control);
  return res;
}

constexpr const char* kResultCaching = "private, no-cache";  // revalidate; 304 costs nothing
constexpr const char* kAssetCaching = "no-cache";

HttpResponse::Producer stream_producer(std::shared_ptr<ResultStream> stream) {
  return [stream](std::string& out) { return stream->pull(out); };
}

}  // namespace

HttpResponse RestHandler::job_result(const HttpRequest& request, const std::string& id, const Caller& caller) const {
  const std::string format = request.param("format").value_or("");
  const bool wants_protobuf = request.header("Accept").find(kProtobufType) != std::string::npos;
  // format and frame are among the route table's values (RestHandler::dispatch checked).
  std::size_t max_points = 0;  // 0: every sample
  if (const auto text = request.param("max_points"); text && !text->empty()) {
    const auto parsed = std::from_chars(text->data(), text->data() + text->size(), max_points);
    if (parsed.ec != std::errc() || parsed.ptr != text->data() + text->size() || max_points < 2) {
      return error_response(400, "INVALID_ARGUMENT", "max_points: expected a whole number of at least 2",
                            {{"max_points", "expected a whole number of at least 2"}});
    }
  }
  const std::string frame_name = request.param("frame").value_or("");
  const std::optional<ExportFrame> export_frame = parse_export_frame(frame_name);
  if (!export_frame) {
    return error_response(400, "INVALID_ARGUMENT", "frame: expected EME2000, GCRF or MOD", {{"frame", "expected EME2000, GCRF or MOD"}});
  }
  if (!frame_name.empty() && format != "oem" && format != "aem") {
    return error_response(400, "INVALID_ARGUMENT", "frame applies to the CCSDS exports (format oem or aem); the other formats keep the engine's frame",
                          {{"frame", "only with format oem or aem"}});
  }
  const v1::Job job = manager_.get(id, caller);  // kNotFound for another tenant's job
  // A finished job's result (a partial one too) no longer changes.
  const bool finished = job.state() == v1::JOB_STATE_SUCCEEDED || job.state() == v1::JOB_STATE_FAILED ||
                     job.state() == v1::JOB_STATE_CANCELLED;
  const std::string resolved = format.empty() ? (wants_protobuf ? "protobuf" : "json") : format;
  const std::string tag = "\"" + id + "-" + std::to_string(job.finished_unix_ms()) + "-" + resolved +
                          (format == "oem" || format == "aem" ? std::string("-") + export_frame_name(*export_frame) : "") +
                          (max_points ? "-" + std::to_string(max_points) : "") + "\"";
  if (finished && matches_if_none_match(request, tag)) {
    return not_modified(tag, kResultCaching);
  }
  HttpResponse res;
  if (finished) {
    res.headers.emplace("ETag", tag);
    res.headers.emplace("Cache-Control", kResultCaching);
  }
  if (format == "oem" || format == "aem" || format == "czml" || format == "summary_csv") {  // built whole
    if (max_points) {
      return error_response(400, "INVALID_ARGUMENT", "max_points applies to json, csv and protobuf, not " + format,
                            {{"max_points", "not for " + format}});
    }
    const v1::Result result = manager_.result(id, caller);
    if (result.partial()) res.headers.emplace(kPartialHeader, "partial");
    TextExport text = export_result(format, job, result, *export_frame);
    res.headers.emplace("Content-Disposition", "attachment; filename=\"" + text.filename + "\"");
    res.content_type = text.content_type;
    res.body = std::move(text.content);
    return res;
  }
  v1::Result header = manager_.result_header(id);  // kFailedPrecondition without a result
  const std::size_t header_inline = static_cast<std::size_t>(header.samples_size());
  v1::Result frame = header;
  frame.clear_samples();
  if (frame.partial()) res.headers.emplace(kPartialHeader, "partial");
  std::shared_ptr<ResultStream> stream;
  if (format == "csv") {
    res.headers.emplace("Content-Disposition", "attachment; filename=\"" + export_file_stem(job, frame) + ".csv\"");
    res.content_type = "text/csv";
    auto writer = std::make_shared<const CsvWriter>(frame, result_epoch_utc(job.spec()));
    stream = std::make_shared<ResultStream>(manager_, id, std::move(header), writer->header(), "",
                                            [writer](std::string& out, const v1::Sample& s) { writer->append_row(out, s); }, "");
  } else if (format == "protobuf" || (format.empty() && wants_protobuf)) {
    res.content_type = kProtobufType;
    v1::Result before = frame;
    before.clear_abscissa();
    v1::Result after;
    if (frame.has_abscissa()) *after.mutable_abscissa() = frame.abscissa();
    stream = std::make_shared<ResultStream>(manager_, id, std::move(header), before.SerializeAsString(),
                                            after.SerializeAsString(), append_sample_protobuf, "");
  } else {
    res.content_type = "application/json";
    JsonAroundSamples around = json_around_samples(frame);
    stream = std::make_shared<ResultStream>(manager_, id, std::move(header), std::move(around.before),
                                            std::move(around.after), append_sample_json, ",");
  }
  if (max_points) stream->decimate(manager_.stored_sample_count(id) + header_inline, max_points);
  res.producer = stream_producer(std::move(stream));
  return res;
}

// The summary, columns and abscissa without the samples (#14 item 12): what the dashboard's
// summary panel needs, in a few KB whatever the result's length.
HttpResponse RestHandler::job_result_header(const std::string& id, const Caller& caller) const {
  manager_.get(id, caller);  // kNotFound for another tenant's job
  v1::Result header = manager_.result_header(id);
  header.clear_samples();    // a result stored by schema 1 holds its samples inline
  return message_response(200, header);
}

HttpResponse RestHandler::job_events(const std::string& id, const Caller& caller) const {
  auto watch = std::make_shared<JobWatch>(manager_, id, caller);
  watch->set_max_lag(config_.watch_max_lag_samples);
  HttpResponse res;
  res.content_type = "text/event-stream";
  res.headers.emplace("Cache-Control", "no-cache");
  res.headers.emplace("X-Accel-Buffering", "no");
  // A keep-alive comment after a second of silence: a client that left is noticed at the
  // transport's next write, and proxies do not time the stream out.
  auto last_sent = std::make_shared<std::chrono::steady_clock::time_point>(std::chrono::steady_clock::now());
  res.producer = [this, watch, last_sent](std::string& out) {
    if (stopping_ || watch->finished()) return false;
    const auto now = std::chrono::steady_clock::now();
    // What is ready, up to a bounded piece: a fast reader catches up in few pulls.
    constexpr std::size_t kPieceBytes = 256 * 1024;
    while (out.size() < kPieceBytes) {
      const auto event = watch->next(std::chrono::milliseconds(0));
      if (!event) break;
      const char* type = event->has_status() ? "status" : event->has_unit_rows() ? "unit_rows" : "samples";
      out += "id: " + std::to_string(event->sequence()) + "\nevent: " + type + "\ndata: " +
             job_event_json(*event, [this](const v1::Job& job) { return cached_job_json(job); }) + "\n\n";
      *last_sent = now;
    }
    if (out.empty() && now - *last_sent >= std::chrono::seconds(1)) {
      out += ": keep-alive\n\n";
      *last_sent = now;
    }
    return !watch->finished();
  };
  return res;
}

std::string RestHandler::cached_job_json(const v1::Job& job) const {
  std::string bytes = job.SerializeAsString();
  {
    std::lock_guard lock(job_json_mutex_);
    const auto it = job_json_.find(job.id());
    if (it != job_json_.end() && it->second.first == bytes) return it->second.second;
  }
  std::string json = to_json(job);
  std::lock_guard lock(job_json_mutex_);
  if (job_json_.size() >= 1024) job_json_.clear();  // bounded; the live jobs fill it again
  job_json_[job.id()] = {std::move(bytes), json};
  return json;
}

HttpResponse RestHandler::preset(const std::string& name) const {
  if (const auto p = presets_.find(name)) return message_response(200, *p);
  return error_response(404, "NOT_FOUND", "no preset \"" + name + "\" (GET /v1/presets lists them)");
}

HttpResponse RestHandler::whoami(const Caller& caller) const {
  return json_response(
      200, dump(json{{"tenant", caller.tenant}, {"admin", caller.admin}, {"tokens_required", auth_.tokens_enabled()}}));
}

HttpResponse RestHandler::readiness() const {
  const bool store = manager_.store_writable();
  // A store of this replica's own (SQLite) that fails writes takes it out of service; a shared
  // database that is away does not: every replica would leave the Service together, and clients
  // would meet refused connections instead of 503 UNAVAILABLE with its reason (README "Running
  // a cluster"). The body says which.
  const bool shared = !config_.store_url.empty();
  const bool ready = manager_.accepting() && !stopping_ && (store || shared);
  return json_response(ready ? 200 : 503, dump(json{{"status", ready ? "ready" : "not ready"},
                                                    {"store", store ? "writable" : shared ? "unreachable" : "writes failing"},
                                                    {"queue_depth", manager_.queue_depth()},
                                                    {"workers", manager_.worker_count()},
                                                    {"busy_workers", manager_.busy_workers()}}));
}

// The build's OpenAPI document (server/api/openapi.*), with an ETag of its content: it changes
// only with the build.
HttpResponse RestHandler::openapi(const HttpRequest& request) const {
  static const std::string tag = [] {
    const std::string& text = openapi_document_text();
    return "\"openapi-" + std::to_string(std::hash<std::string>{}(text)) + "\"";
  }();
  if (matches_if_none_match(request, tag)) return not_modified(tag, kAssetCaching);
  HttpResponse res = json_response(200, openapi_document_text());
  res.headers.emplace("ETag", tag);
  res.headers.emplace("Cache-Control", kAssetCaching);
  return res;
}

// The dashboard's files: only regular files inside the web root, reached by segments that are
// neither "." nor ".." (the path is already decoded, so "%2e%2e" arrives as ".." here).
HttpResponse RestHandler::static_file(const HttpRequest& request) const {
  const auto not_found = [&] { return error_response(404, "NOT_FOUND", "no route GET " + request.path); };
  if (config_.web_root.empty() || request.path.empty() || request.path[0] != '/') return not_found();
  std::filesystem::path file = config_.web_root;
  std::string_view rest = std::string_view(request.path).substr(1);
  while (!rest.empty()) {
    const std::size_t slash = rest.find('/');
    const std::string_view segment = rest.substr(0, slash);
    if (segment == "." || segment == ".." || segment.find('\0') != std::string_view::npos ||
        segment.find('\\') != std::string_view::npos) {
      return not_found();
    }
    if (!segment.empty()) file /= std::string(segment);
    if (slash == std::string_view::npos) break;
    rest.remove_prefix(slash + 1);
  }
  std::error_code ec;
  if (std::filesystem::is_directory(file, ec)) {
    // "/docs" -> "/docs/": the page's relative links (docs.js) resolve inside its directory.
    if (request.path.back() != '/') {
      HttpResponse moved;
      moved.status = 301;
      moved.headers.emplace("Location", request.path + "/");
      return moved;
    }
    file /= "index.html";
  }
  if (!std::filesystem::is_regular_file(file, ec)) return not_found();
  // The tag is the file's size and time; the build's gzip copy beside it (file.gz, no older than
  // the file) is served as is to clients that accept it.
  const auto size = std::filesystem::file_size(file, ec);
  const auto modified = std::filesystem::last_write_time(file, ec);
  char tag_text[64];
  std::snprintf(tag_text, sizeof tag_text, "\"%llx-%llx\"", static_cast<unsigned long long>(size),
                static_cast<unsigned long long>(modified.time_since_epoch().count()));
  const std::string tag = tag_text;
  if (matches_if_none_match(request, tag)) return not_modified(tag, kAssetCaching);
  std::filesystem::path packed = file;
  packed += ".gz";
  const bool serve_packed = accepts_gzip(request.header("Accept-Encoding")) &&
                            std::filesystem::is_regular_file(packed, ec) &&
                            std::filesystem::last_write_time(packed, ec) >= modified && !ec;
  std::ifstream in(serve_packed ? packed : file, std::ios::binary);
  if (!in) return not_found();
  HttpResponse res;
  res.content_type = content_type_of(file);
  res.headers.emplace("Cache-Control", kAssetCaching);
  res.headers.emplace("ETag", tag);
  if (serve_packed) {
    res.headers.emplace("Content-Encoding", "gzip");
    res.headers.emplace("Vary", "Accept-Encoding");
    res.headers.find("ETag")->second.insert(tag.size() - 1, "-gz");
  }
  res.body.assign(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
  return res;
}

}  // namespace orbitlab::server
