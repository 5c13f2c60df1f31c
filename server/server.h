#pragma once
// Server: assembles the store, job manager, gRPC service and REST gateway from a ServerConfig,
// and owns their threads. start() binds both listeners (port 0 picks a free one) and writes
// DATA_DIR/ports.json; stop() shuts down gracefully: listeners first, then the job manager
// drains, then the store closes.

#include <memory>
#include <string>
#include <thread>

#include "server/config.h"

namespace grpc {
class Server;
}

namespace orbitlab::server {

class JobStore;
class JobManager;
class GrpcJobService;
class RestGateway;
class Metrics;
class PresetCatalog;
class Authenticator;

struct PostgresStoreOptions;
// The PostgreSQL store's options from the configuration (URL, password file, pool size).
PostgresStoreOptions postgres_options(const ServerConfig& config, unsigned workers);

class Server {
 public:
  // Opens the data directory and the store; throws with a clear reason if either is unusable.
  explicit Server(ServerConfig config);
  ~Server();
  void start();
  void stop();
  int http_port() const { return http_port_; }
  int grpc_port() const { return grpc_port_; }

 private:
  ServerConfig config_;
  std::string tls_cert_pem_, tls_key_pem_;  // of --tls-cert/--tls-key, for the gRPC listener
  std::unique_ptr<Metrics> metrics_;
  std::unique_ptr<PresetCatalog> presets_;
  std::unique_ptr<Authenticator> auth_;
  std::unique_ptr<JobStore> store_;
  std::unique_ptr<JobManager> manager_;
  std::unique_ptr<GrpcJobService> grpc_service_;
  std::unique_ptr<grpc::Server> grpc_server_;
  std::unique_ptr<RestGateway> rest_;
  std::thread http_thread_;
  int http_port_ = 0;
  int grpc_port_ = 0;
  bool stopped_ = false;
};

}  // namespace orbitlab::server
