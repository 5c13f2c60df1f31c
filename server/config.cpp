#include "server/config.h"

#include <CLI/CLI.hpp>

#include <stdexcept>

namespace orbitlab::server {

std::pair<std::string, int> split_listen_address(const std::string& flag,
                                                 const std::string& value) {
  const auto colon = value.rfind(':');
  if (colon == std::string::npos || colon == 0) {
    throw std::invalid_argument(flag + " must be HOST:PORT, got \"" + value + "\"");
  }
  std::string host = value.substr(0, colon);
  if (host.size() > 2 && host.front() == '[' && host.back() == ']') {
    host = host.substr(1, host.size() - 2);
  }
  int port = -1;
  try {
    std::size_t used = 0;
    port = std::stoi(value.substr(colon + 1), &used);
    if (used != value.size() - colon - 1) port = -1;
  } catch (const std::exception&) {
  }
  if (port < 0 || port > 65535) {
    throw std::invalid_argument(flag + " has an invalid port in \"" + value + "\"");
  }
  return {host, port};
}

void check_store_url(const std::string& url) {
  if (url.empty()) return;
  if (url.rfind("postgresql://", 0) != 0 && url.rfind("postgres://", 0) != 0) {
    throw std::invalid_argument("--store takes postgresql://USER@HOST:PORT/DB (without it: SQLite in --data-dir)");
  }
  // A password on the command line is visible to every user of the machine (ps, /proc).
  const std::string authority = url.substr(url.find("//") + 2, url.find_first_of("/?", url.find("//") + 2) -
                                                                    (url.find("//") + 2));
  const auto at = authority.find('@');
  if ((at != std::string::npos && authority.substr(0, at).find(':') != std::string::npos) ||
      url.find("password=") != std::string::npos) {
    throw std::invalid_argument(
        "--store must not hold a password: put it in --store-password-file or PGPASSFILE");
  }
}

bool parse_config(int argc, char** argv, ServerConfig& c, int& exit_code) {
  CLI::App app{"orbitlab-server: spacecraft flight-dynamics simulation service"};
  app.set_config("--config", "", "config file (key = value, keys are the long flag names)");
  app.add_option("--http-listen", c.http_listen, "REST/dashboard address HOST:PORT (port 0: any)")
      ->capture_default_str();
  app.add_option("--grpc-listen", c.grpc_listen, "gRPC address HOST:PORT (port 0: any)")
      ->capture_default_str();
  app.add_option("--data-dir", c.data_dir, "directory of the job store and ports.json")
      ->capture_default_str();
  app.add_option("--store", c.store_url,
                 "job store: empty for SQLite in --data-dir, or postgresql://USER@HOST:PORT/DB[?sslmode=...] "
                 "shared by replicas (password: --store-password-file or PGPASSFILE)");
  app.add_option("--store-password-file", c.store_password_file,
                 "file holding the PostgreSQL password (first line)")
      ->check(CLI::ExistingFile);
  app.add_option("--store-pool-size", c.store_pool_size,
                 "PostgreSQL connections per replica (0: workers + 4)")
      ->capture_default_str();
  app.add_option("--lease-s", c.lease_s,
                 "lease of a running job in the store: another replica takes the job over once it expires")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  app.add_option("--heartbeat-s", c.heartbeat_s, "how often a replica renews its leases (below --lease-s)")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  app.add_option("--replica-name", c.replica_name,
                 "this replica's name in the store's leases (default: host name, pid, random; in "
                 "Kubernetes the pod name)");
  app.add_option("--queue-poll-s", c.queue_poll_s,
                 "how often idle workers look in the store for jobs submitted to other replicas")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  app.add_option("--retain-days", c.retain_days,
                 "delete finished jobs (succeeded, failed, cancelled) and their results this many days after "
                 "they finished, fractions allowed (0: keep every job)")
      ->check(CLI::NonNegativeNumber)
      ->capture_default_str();
  app.add_option("--web-root", c.web_root, "directory of the dashboard's static files");
  app.add_option("--workers", c.workers, "simulation worker threads (0: one per core)")
      ->capture_default_str();
  app.add_option("--queue-capacity", c.queue_capacity, "queued jobs before submissions get 429")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  app.add_option("--max-queued-per-tenant", c.max_queued_per_tenant,
                 "queued jobs one tenant may hold (0: with --tokens a quarter of --queue-capacity, "
                 "else all of it)")
      ->capture_default_str();
  app.add_option("--max-running-per-tenant", c.max_running_per_tenant,
                 "jobs one tenant may run at once (0: with --tokens all workers but one, else all)")
      ->capture_default_str();
  app.add_option("--max-duration-s", c.max_duration_s, "longest simulated duration a job may ask")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  app.add_option("--max-samples", c.max_samples, "most samples a job may store")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  app.add_option("--max-integration-steps", c.max_integration_steps,
                 "most integration steps a job may ask (all its runs and trials together)")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  app.add_option("--max-attempts", c.max_attempts,
                 "runs of a job interrupted by crashes before it is marked FAILED")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  app.add_option("--max-body-bytes", c.max_body_bytes, "largest accepted HTTP request body")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  app.add_option("--drain-timeout-s", c.drain_timeout_s,
                 "on SIGTERM, how long running jobs may finish before they are re-queued")
      ->check(CLI::NonNegativeNumber)
      ->capture_default_str();
  app.add_flag("--check-store", c.check_store,
               "check every page of the job store in --data-dir (PRAGMA quick_check), print the "
               "outcome and exit: 0 sound, 1 damaged (start-up checks only the header and schema)");
  app.add_option("--import-sqlite", c.import_sqlite_dir,
                 "copy the SQLite store of this data directory (its server stopped) into --store, "
                 "then exit; jobs already there are skipped, so an interrupted import runs again")
      ->check(CLI::ExistingDirectory);
  app.add_option("--log-level", c.log_level, "trace, debug, info, warn, error")
      ->check(CLI::IsMember({"trace", "debug", "info", "warn", "error"}))
      ->capture_default_str();
  app.add_option("--watch-max-lag-samples", c.watch_max_lag_samples,
                 "a live watcher this far behind skips to the latest samples (0: never)")
      ->capture_default_str();
  app.add_option("--tokens", c.tokens_file,
                 "access tokens: JSON list of {tenant, token_sha256, admin} (only hashes)");
  app.add_option("--allow-anonymous", c.allow_anonymous,
                 "accept requests without a token (default: only when there is no --tokens)");
  app.add_option("--rate-limit-rps", c.rate_limit_rps, "requests a second per token (0: no limit)")
      ->check(CLI::NonNegativeNumber)
      ->capture_default_str();
  app.add_option("--rate-limit-burst", c.rate_limit_burst, "requests a token may make at once")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  app.add_option("--tls-cert", c.tls_cert_file, "PEM certificate chain: serve both listeners over TLS");
  app.add_option("--tls-key", c.tls_key_file, "PEM private key of --tls-cert");
  app.add_option("--allowed-hosts", c.allowed_hosts,
                 "Host names the REST API answers besides IP addresses and localhost (name, .domain "
                 "for subdomains, * for any; comma-separated)")
      ->delimiter(',');
  app.add_option("--cors-origin", c.cors_origins,
                 "origins (scheme://host[:port], or *) whose pages may call the REST API: CORS headers "
                 "and preflight (default: none; comma-separated)")
      ->delimiter(',');
  app.add_option("--http-threads", c.http_threads, "threads running REST requests and event-stream pulls")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  app.add_option("--max-connections", c.max_connections, "HTTP connections of all clients together")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  app.add_option("--max-connections-per-client", c.max_connections_per_client,
                 "HTTP connections one remote address may hold (behind a proxy: all clients)")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  app.add_option("--http-header-timeout-s", c.http_header_timeout_s,
                 "a request's head must arrive within this, from its first byte")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  app.add_option("--http-body-timeout-s", c.http_body_timeout_s, "a request's body must arrive within this")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  app.add_option("--http-idle-timeout-s", c.http_idle_timeout_s,
                 "a connection with no request for this long is closed")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  app.add_option("--http-send-timeout-s", c.http_send_timeout_s,
                 "a client that reads nothing of its response or watch stream (REST and gRPC) for "
                 "this long is disconnected")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  app.add_option("--max-grpc-watchers", c.max_grpc_watchers,
                 "gRPC WatchJob streams at once (each holds a thread); per address at most "
                 "--max-connections-per-client")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  app.add_option("--http-gzip-level", c.http_gzip_level,
                 "gzip level of JSON/CSV/text answers for clients that accept it (0: never compress)")
      ->check(CLI::Range(0, 9))
      ->capture_default_str();
  try {
    app.parse(argc, argv);
    if (c.tls_cert_file.empty() != c.tls_key_file.empty()) {
      throw std::invalid_argument("--tls-cert and --tls-key go together");
    }
    if (c.allow_anonymous == false && c.tokens_file.empty()) {
      throw std::invalid_argument("--allow-anonymous=false needs --tokens (or no one could call the server)");
    }
    split_listen_address("--http-listen", c.http_listen);
    split_listen_address("--grpc-listen", c.grpc_listen);
    check_store_url(c.store_url);
    if (!c.import_sqlite_dir.empty() && c.store_url.empty()) {
      throw std::invalid_argument("--import-sqlite needs --store postgresql://... (where to copy the jobs to)");
    }
    if (c.heartbeat_s >= c.lease_s) {
      throw std::invalid_argument("--heartbeat-s must be below --lease-s (a lease must be renewed before it expires)");
    }
  } catch (const CLI::ParseError& e) {
    exit_code = app.exit(e);
    return false;
  } catch (const std::invalid_argument& e) {
    std::fprintf(stderr, "%s\n", e.what());
    exit_code = 2;
    return false;
  }
  return true;
}

}  // namespace orbitlab::server
