// orbitlab-server: parses the configuration, starts the service and waits for SIGTERM/SIGINT.

#include <sys/resource.h>

#include <chrono>
#include <csignal>
#include <filesystem>
#include <cstdio>

#include <spdlog/spdlog.h>

#include "server/config.h"
#include "server/server.h"
#include "server/store/postgres_job_store.h"
#include "server/store/sqlite_job_store.h"
#include "server/store/store_import.h"

int main(int argc, char** argv) {
  orbitlab::server::ServerConfig config;
  int exit_code = 0;
  if (!orbitlab::server::parse_config(argc, argv, config, exit_code)) return exit_code;

  spdlog::set_pattern("%Y-%m-%dT%H:%M:%S.%e%z %^%l%$ [%t] %v");
  spdlog::set_level(spdlog::level::from_str(config.log_level));

  // Block the stop signals in every thread; this one waits for them.
  sigset_t stop_signals;
  sigemptyset(&stop_signals);
  sigaddset(&stop_signals, SIGTERM);
  sigaddset(&stop_signals, SIGINT);
  pthread_sigmask(SIG_BLOCK, &stop_signals, nullptr);
  std::signal(SIGPIPE, SIG_IGN);
  // A file-size limit (RLIMIT_FSIZE) reached by the store must fail a write, not end the process:
  // the job store reports it as a full disk.
  std::signal(SIGXFSZ, SIG_IGN);

  // Every HTTP connection is a descriptor: take the hard limit (Debian's soft default of 1024
  // would cap the server near a thousand clients, whatever --max-connections says).
  if (rlimit files{}; getrlimit(RLIMIT_NOFILE, &files) == 0 && files.rlim_cur < files.rlim_max) {
    files.rlim_cur = files.rlim_max;
    setrlimit(RLIMIT_NOFILE, &files);
  }

  if (config.check_store) {  // on demand: reads the whole store, which start-up does not
    try {
      if (!std::filesystem::is_regular_file(config.data_dir / "orbitlab.db")) {
        std::printf("%s: no job store here\n", (config.data_dir / "orbitlab.db").c_str());
        return 1;
      }
      orbitlab::server::SqliteJobStore store(config.data_dir / "orbitlab.db");
      const std::string outcome = store.check_integrity();
      std::printf("%s: %s\n", (config.data_dir / "orbitlab.db").c_str(), outcome.c_str());
      return outcome == "ok" ? 0 : 1;
    } catch (const std::exception& e) {
      std::printf("%s: %s\n", (config.data_dir / "orbitlab.db").c_str(), e.what());
      return 1;
    }
  }

  if (!config.import_sqlite_dir.empty()) {
    try {
      orbitlab::server::SqliteJobStore from(config.import_sqlite_dir / "orbitlab.db");
      orbitlab::server::PostgresJobStore to(orbitlab::server::postgres_options(config, 1));
      auto last = std::chrono::steady_clock::now();
      const auto counts = orbitlab::server::import_sqlite_store(
          from, to, [&](const orbitlab::server::ImportCounts& c, std::int64_t total) {
            if (std::chrono::steady_clock::now() - last < std::chrono::seconds(2)) return;
            last = std::chrono::steady_clock::now();
            spdlog::info("import: {} of {} jobs", c.jobs + c.skipped, total);
          });
      std::printf("imported %lld jobs (%lld results, %lld samples) into %s; %lld already there\n",
                  static_cast<long long>(counts.jobs), static_cast<long long>(counts.results),
                  static_cast<long long>(counts.samples), to.display_url().c_str(),
                  static_cast<long long>(counts.skipped));
      return 0;
    } catch (const std::exception& e) {
      std::fprintf(stderr, "import failed: %s\n", e.what());
      return 1;
    }
  }

  try {
    orbitlab::server::Server server(config);
    server.start();
    int signal_number = 0;
    sigwait(&stop_signals, &signal_number);
    spdlog::info("received signal {}", signal_number);
    server.stop();
  } catch (const std::exception& e) {
    spdlog::critical("cannot run: {}", e.what());
    return 1;
  }
  return 0;
}
