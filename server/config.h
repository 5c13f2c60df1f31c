#pragma once
// Server configuration: command-line flags, optionally preceded by a config file (--config,
// TOML-style `key = value` with the long flag names as keys). Flags override the file.

#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

namespace orbitlab::server {

struct ServerConfig {
  std::string http_listen = "127.0.0.1:8080";
  std::string grpc_listen = "127.0.0.1:50051";
  std::filesystem::path data_dir = "data";
  // The job store: empty for SQLite in data_dir (one process); postgresql://USER@HOST:PORT/DB
  // for a PostgreSQL store that several replicas share (#15). Its password never comes from the
  // command line: store_password_file, or libpq's PGPASSFILE / ~/.pgpass.
  std::string store_url;
  std::filesystem::path store_password_file;
  unsigned store_pool_size = 0;  // connections per replica (0: workers + 4)
  // Leases of running jobs in a shared store: renewed every heartbeat, taken over by another
  // replica once expired (README "Running a cluster").
  double lease_s = 30;
  double heartbeat_s = 10;
  std::string replica_name;  // the owner of this replica's leases (default: host, pid, random)
  double queue_poll_s = 0.5;  // how often idle workers look for jobs submitted elsewhere
  // Finished jobs are deleted with their results this many days after they finished (#19);
  // 0 keeps them. One replica of a cluster sweeps at a time.
  double retain_days = 0;
  std::filesystem::path web_root;  // default: the dashboard built next to the binary
  unsigned workers = 0;            // 0: one per core
  std::size_t queue_capacity = 256;
  // Between tenants (#14 item 5), 0 = automatic: with --tokens (several tenants) a tenant may
  // queue a quarter of --queue-capacity and run on all workers but one (at least one); without
  // tokens there is one tenant, who may use the whole queue and every worker.
  std::size_t max_queued_per_tenant = 0;
  unsigned max_running_per_tenant = 0;
  double max_duration_s = 400.0 * 86400.0;  // a year of maintenance and more
  std::size_t max_samples = 200000;
  double max_integration_steps = 5e8;  // of all a job's integrations together (a few minutes' work)
  std::uint32_t max_attempts = 3;
  std::size_t max_body_bytes = 1 << 20;
  double drain_timeout_s = 10.0;
  // A live watcher (SSE, WatchJob) further behind than this skips to the latest samples.
  std::size_t watch_max_lag_samples = 100000;
  std::string log_level = "info";
  bool check_store = false;  // check every page of the store, report and exit (no serving)
  // Copy the SQLite store of this data directory into --store (PostgreSQL) and exit.
  std::filesystem::path import_sqlite_dir;
  // Access control (README "Operating orbitlab"): without a tokens file every request is
  // anonymous and an operator's; with one, anonymous requests only if allow_anonymous.
  std::filesystem::path tokens_file;
  std::optional<bool> allow_anonymous;
  double rate_limit_rps = 100;   // per token (anonymous: one bucket); 0: no limit
  double rate_limit_burst = 200;
  // TLS for both listeners when both paths are given (PEM).
  std::filesystem::path tls_cert_file;
  std::filesystem::path tls_key_file;
  // Host header values the REST API answers besides IP literals and localhost (DNS rebinding,
  // #14 item 9): "name", ".domain" for its subdomains, "*" for any. Probes are exempt.
  std::vector<std::string> allowed_hosts;
  // Origins (scheme://host[:port], or "*") whose pages may call the REST API (CORS, preflight
  // answered); empty: none, and state-changing requests from other sites are refused.
  std::vector<std::string> cors_origins;
  // The HTTP front (server/api/rest_gateway.cpp): how many connections a client may hold and how
  // long a request may take, so idle or slow sockets cannot take the API away (#14 item 2).
  unsigned http_threads = 8;                     // threads running REST routes and stream pulls
  std::size_t max_connections = 10000;           // all clients (also capped by the open-files limit)
  std::size_t max_connections_per_client = 64;   // per remote address (behind a proxy: all of them)
  double http_header_timeout_s = 10;   // a request's head, once its first byte has arrived
  double http_body_timeout_s = 60;     // a request's body
  double http_idle_timeout_s = 60;     // a connection waiting for its (next) request
  double http_send_timeout_s = 30;     // a response or watch stream (REST, gRPC) the client stops reading
  std::size_t max_grpc_watchers = 512;  // WatchJob streams at once (each holds a gRPC thread)
  int http_gzip_level = 1;             // zlib level of gzip answers (0: never compress)
};

// Splits "host:port"; throws std::invalid_argument with the flag name in the message.
std::pair<std::string, int> split_listen_address(const std::string& flag, const std::string& value);

// Refuses what --store cannot take (another scheme, a password in the URL): invalid_argument.
void check_store_url(const std::string& url);

// Parses argv. Returns false and sets exit_code when the process should exit (help, bad flags).
bool parse_config(int argc, char** argv, ServerConfig& config, int& exit_code);

}  // namespace orbitlab::server
