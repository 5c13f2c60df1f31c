#include "server/server.h"

#include <grpcpp/ext/proto_server_reflection_plugin.h>
#include <grpcpp/grpcpp.h>
#include <grpcpp/health_check_service_interface.h>
#include <spdlog/spdlog.h>

#include <fstream>
#include <sstream>
#include <system_error>
#include <thread>

#include "server/api/grpc_service.h"
#include "server/api/rest_gateway.h"
#include "server/auth/access_tokens.h"
#include "server/jobs/job_manager.h"
#include "server/presets.h"
#include "server/store/postgres_job_store.h"
#include "server/store/sqlite_job_store.h"
#include "server/util/metrics.h"

namespace orbitlab::server {

namespace {

void write_ports_file(const std::filesystem::path& dir, int http, int grpc_port) {
  // Written to a temporary name and renamed, so a reader never sees half a file.
  const auto final_path = dir / "ports.json";
  const auto temp_path = dir / "ports.json.tmp";
  {
    std::ofstream out(temp_path, std::ios::trunc);
    out << "{\"http\": " << http << ", \"grpc\": " << grpc_port << "}\n";
    // Checked after the flush and the close: on a full disk the buffered write only fails
    // there, and an empty ports.json would be renamed into place (#14 item 7).
    out.close();
    if (!out) {
      std::filesystem::remove(temp_path);
      throw std::runtime_error("cannot write " + temp_path.string() + " (disk full?)");
    }
  }
  std::filesystem::rename(temp_path, final_path);
}

std::string read_pem(const std::filesystem::path& file, const char* flag) {
  std::ifstream in(file);
  std::stringstream text;
  text << in.rdbuf();
  if (!in || text.str().find("-----BEGIN") == std::string::npos) {
    throw std::runtime_error(std::string(flag) + " " + file.string() + " is not a readable PEM file");
  }
  return text.str();
}

std::string read_password(const std::filesystem::path& file) {
  std::ifstream in(file);
  std::string line;
  if (!in || !std::getline(in, line)) {
    throw std::runtime_error("--store-password-file " + file.string() + " cannot be read");
  }
  while (!line.empty() && (line.back() == '\r' || line.back() == ' ')) line.pop_back();
  return line;
}

// The PostgreSQL store, waiting a bounded time for the database: a replica that starts before
// its database (a cluster coming up) retries instead of failing at once.
std::unique_ptr<JobStore> open_postgres(const ServerConfig& config, unsigned workers) {
  const PostgresStoreOptions options = postgres_options(config, workers);
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(60);
  for (auto wait = std::chrono::milliseconds(250);; wait = std::min(wait * 2, std::chrono::milliseconds(5000))) {
    try {
      auto store = std::make_unique<PostgresJobStore>(options);
      spdlog::info("job store {} (schema {}, pool of {})", store->display_url(), store->schema_version(),
                   options.pool_size);
      return store;
    } catch (const StoreUnavailable& e) {
      if (std::chrono::steady_clock::now() + wait > deadline) throw;
      spdlog::warn("job store not reachable yet: {}; retrying in {} ms", e.what(), wait.count());
      std::this_thread::sleep_for(wait);
    }
  }
}

}  // namespace

PostgresStoreOptions postgres_options(const ServerConfig& config, unsigned workers) {
  PostgresStoreOptions options;
  options.url = config.store_url;
  if (!config.store_password_file.empty()) options.password = read_password(config.store_password_file);
  options.pool_size = config.store_pool_size ? config.store_pool_size : workers + 4;
  return options;
}

Server::Server(ServerConfig config) : config_(std::move(config)) {
  if (config_.web_root.empty()) config_.web_root = ORBITLAB_DEFAULT_WEB_ROOT;
  std::error_code ec;
  std::filesystem::create_directories(config_.data_dir, ec);
  if (ec || !std::filesystem::is_directory(config_.data_dir)) {
    throw std::runtime_error("data directory " + config_.data_dir.string() +
                             " cannot be created: " + (ec ? ec.message() : "not a directory"));
  }
  metrics_ = std::make_unique<Metrics>();
  presets_ = std::make_unique<PresetCatalog>(PresetCatalog::built_in());
  std::optional<AccessTokens> tokens;
  if (!config_.tokens_file.empty()) tokens = AccessTokens::load(config_.tokens_file);
  const bool anonymous = config_.allow_anonymous.value_or(!tokens);
  auth_ = std::make_unique<Authenticator>(std::move(tokens), anonymous, config_.rate_limit_rps,
                                          config_.rate_limit_burst);
  if (!config_.tls_cert_file.empty()) {  // read (and checked) once, before anything listens
    tls_cert_pem_ = read_pem(config_.tls_cert_file, "--tls-cert");
    tls_key_pem_ = read_pem(config_.tls_key_file, "--tls-key");
  }
  const unsigned workers = config_.workers ? config_.workers : std::max(1u, std::thread::hardware_concurrency());
  if (config_.store_url.empty()) {
    store_ = std::make_unique<SqliteJobStore>(config_.data_dir / "orbitlab.db");
  } else {
    store_ = open_postgres(config_, workers);
  }

  JobManagerConfig jm;
  jm.workers = config_.workers;
  jm.queue_capacity = config_.queue_capacity;
  const auto ms = [](double seconds) { return std::chrono::milliseconds(static_cast<long>(seconds * 1000)); };
  jm.owner = config_.replica_name;
  jm.lease = ms(config_.lease_s);
  jm.heartbeat = ms(config_.heartbeat_s);
  jm.queue_poll = ms(config_.queue_poll_s);
  jm.retain_finished = ms(config_.retain_days * 86400.0);
  // Several tenants (tokens) share the queue and the workers; a lone one has them all.
  const bool tenants = !config_.tokens_file.empty();
  jm.max_queued_per_tenant = config_.max_queued_per_tenant
                                 ? config_.max_queued_per_tenant
                                 : (tenants ? std::max<std::size_t>(1, config_.queue_capacity / 4) : 0);
  jm.max_running_per_tenant = config_.max_running_per_tenant ? config_.max_running_per_tenant
                                                             : (tenants ? std::max(1u, workers - 1) : 0);
  jm.limits.max_duration_s = config_.max_duration_s;
  jm.limits.max_samples = config_.max_samples;
  jm.limits.max_integration_steps = config_.max_integration_steps;
  jm.max_attempts = config_.max_attempts;
  manager_ = std::make_unique<JobManager>(*store_, *metrics_, jm);
  GrpcJobService::WatchLimits watch_limits;
  watch_limits.max_lag_samples = config_.watch_max_lag_samples;
  watch_limits.max_watchers = config_.max_grpc_watchers;
  watch_limits.max_watchers_per_peer = config_.max_connections_per_client;
  watch_limits.send_timeout = std::chrono::milliseconds(static_cast<long>(config_.http_send_timeout_s * 1000));
  grpc_service_ = std::make_unique<GrpcJobService>(*manager_, *presets_, *metrics_, *auth_, watch_limits);
  rest_ = std::make_unique<RestGateway>(*manager_, *presets_, *metrics_, *auth_, config_);

  metrics_->describe("orbitlab_jobs", Metrics::Type::kGauge, "Jobs in the store, by state.");
  metrics_->describe("orbitlab_queue_depth", Metrics::Type::kGauge, "Jobs waiting for a worker.");
  metrics_->describe("orbitlab_workers_busy", Metrics::Type::kGauge, "Workers running a job.");
  metrics_->describe("orbitlab_workers", Metrics::Type::kGauge, "Worker threads.");
  metrics_->describe("orbitlab_worker_busy_seconds_total", Metrics::Type::kCounter,
                     "Seconds workers spent running jobs (utilisation: its rate / orbitlab_workers).");
  metrics_->on_render([this](Metrics& m) {
    try {
      const auto counts = store_->count_by_state();
      for (int s = v1::JOB_STATE_QUEUED; s <= v1::JOB_STATE_CANCELLED; ++s) {
        const auto state = static_cast<v1::JobState>(s);
        const auto it = counts.find(state);
        m.set("orbitlab_jobs", {{"state", v1::JobState_Name(state)}},
              it == counts.end() ? 0.0 : static_cast<double>(it->second));
      }
    } catch (const StoreError&) {
      // The store is away: /metrics still answers, without the store's gauges.
    }
    m.set("orbitlab_queue_depth", {}, static_cast<double>(manager_->queue_depth()));
    m.set("orbitlab_workers_busy", {}, manager_->busy_workers());
    m.set("orbitlab_workers", {}, manager_->worker_count());
    m.set("orbitlab_worker_busy_seconds_total", {}, manager_->busy_seconds());
  });
}

Server::~Server() { stop(); }

void Server::start() {
  manager_->start();

  const auto [grpc_host, grpc_port] = split_listen_address("--grpc-listen", config_.grpc_listen);
  grpc::EnableDefaultHealthCheckService(true);
  // Server reflection (grpc.reflection.v1alpha): tools list the services and fetch the proto
  // without a copy of it. It describes the API only; every call still needs its token.
  grpc::reflection::InitProtoReflectionServerBuilderPlugin();
  grpc::ServerBuilder builder;
  const std::string grpc_address =
      (grpc_host.find(':') != std::string::npos ? "[" + grpc_host + "]" : grpc_host) + ":" +
      std::to_string(grpc_port);
  std::shared_ptr<grpc::ServerCredentials> credentials = grpc::InsecureServerCredentials();
  if (!config_.tls_cert_file.empty()) {
    grpc::SslServerCredentialsOptions tls;
    tls.pem_key_cert_pairs.push_back({tls_key_pem_, tls_cert_pem_});
    credentials = grpc::SslServerCredentials(tls);
  }
  builder.AddListeningPort(grpc_address, credentials, &grpc_port_);
  builder.RegisterService(grpc_service_.get());
  builder.SetMaxReceiveMessageSize(static_cast<int>(config_.max_body_bytes));
  grpc_server_ = builder.BuildAndStart();
  if (!grpc_server_ || grpc_port_ == 0) {
    throw std::runtime_error("cannot listen for gRPC on " + config_.grpc_listen);
  }

  const auto [http_host, http_port] = split_listen_address("--http-listen", config_.http_listen);
  http_port_ = rest_->bind(http_host, http_port);
  http_thread_ = std::thread([this] { rest_->serve(); });

  write_ports_file(config_.data_dir, http_port_, grpc_port_);
  const bool tls = !config_.tls_cert_file.empty();
  spdlog::info("listening http={}:{} grpc={}:{} tls={} tokens={} data_dir={} workers={}", http_host,
               http_port_, grpc_host, grpc_port_, tls ? "on" : "off",
               auth_->tokens_enabled() ? config_.tokens_file.string() : "none (anonymous)",
               config_.data_dir.string(), manager_->worker_count());
  spdlog::info("dashboard at {}://{}:{}/", tls ? "https" : "http", http_host, http_port_);
}

void Server::stop() {
  if (stopped_) return;
  stopped_ = true;
  spdlog::info("shutting down: no new requests; draining running jobs for up to {} s",
               config_.drain_timeout_s);
  if (rest_) rest_->stop();
  if (http_thread_.joinable()) http_thread_.join();
  if (grpc_server_) {
    // Health checkers see NOT_SERVING while the server drains.
    if (auto* health = grpc_server_->GetHealthCheckService()) health->Shutdown();
    grpc_server_->Shutdown(std::chrono::system_clock::now() + std::chrono::seconds(2));
  }
  if (manager_) {
    manager_->shutdown(std::chrono::milliseconds(static_cast<long>(config_.drain_timeout_s * 1000)));
  }
  manager_.reset();
  store_.reset();
  spdlog::info("stopped; job store closed");
}

}  // namespace orbitlab::server
