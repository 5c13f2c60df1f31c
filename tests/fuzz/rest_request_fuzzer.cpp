// libFuzzer target: raw bytes as one HTTP request to the real REST gateway (router, token check,
// JSON handling, static files) listening on 127.0.0.1, backed by a real job manager and store in
// a temporary directory. Properties beyond "no crash, no sanitizer report": the gateway answers
// with an HTTP status line or closes, and never serves the file placed beside its web root.
#include <arpa/inet.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <unistd.h>

#include <cstddef>
#include <cstdint>
#include <cerrno>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <memory>
#include <string>
#include <string_view>
#include <thread>

#include <spdlog/spdlog.h>

#include "server/api/rest_gateway.h"
#include "server/auth/access_tokens.h"
#include "server/presets.h"
#include "server/store/sqlite_job_store.h"

namespace {

using namespace orbitlab::server;
constexpr const char* kSecret = "ORBITLAB-FUZZ-SECRET-BESIDE-THE-WEB-ROOT";

struct Fixture {
  std::filesystem::path dir;
  ServerConfig config;
  Metrics metrics;
  PresetCatalog presets = PresetCatalog::built_in();
  std::unique_ptr<SqliteJobStore> store;
  std::unique_ptr<JobManager> manager;
  std::unique_ptr<Authenticator> auth;
  std::unique_ptr<RestGateway> gateway;
  std::thread serving;
  int port = 0;

  Fixture() {
    spdlog::set_level(spdlog::level::off);
    dir = std::filesystem::temp_directory_path() / ("orbitlab-fuzz-" + std::to_string(::getpid()));
    std::filesystem::remove_all(dir);
    std::filesystem::create_directories(dir / "web" / "sub");
    std::ofstream(dir / "web" / "index.html") << "<html>orbitlab</html>";
    std::ofstream(dir / "secret.txt") << kSecret;
    config.web_root = dir / "web";
    config.max_body_bytes = 64 * 1024;
    config.allowed_hosts = {"x"};  // the corpus's Host, so that inputs reach the routes
    store = std::make_unique<SqliteJobStore>(dir / "orbitlab.db");
    JobManagerConfig jm;
    jm.workers = 1;
    jm.queue_capacity = 4;
    jm.limits.max_duration_s = 600;  // whatever is accepted runs in milliseconds
    jm.limits.max_samples = 100;
    manager = std::make_unique<JobManager>(*store, metrics, jm);
    manager->start();
    auth = std::make_unique<Authenticator>(
        AccessTokens::parse(R"([{"tenant": "fuzz", "token_sha256": ")" + sha256_hex("fuzz-token") + R"("}])", "fuzz"),
        true, 0, 1);
    gateway = std::make_unique<RestGateway>(*manager, presets, metrics, *auth, config);
    port = gateway->bind("127.0.0.1", 0);
    serving = std::thread([this] { gateway->serve(); });
  }
};

Fixture& fixture() {
  static Fixture* f = new Fixture();  // lives for the process: libFuzzer exits without unwinding
  return *f;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  Fixture& f = fixture();
  const int sock = ::socket(AF_INET, SOCK_STREAM, 0);
  if (sock < 0) return 0;
  sockaddr_in address{};
  address.sin_family = AF_INET;
  address.sin_port = htons(static_cast<std::uint16_t>(f.port));
  address.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  timeval timeout{2, 0};
  ::setsockopt(sock, SOL_SOCKET, SO_RCVTIMEO, &timeout, sizeof timeout);
  ::setsockopt(sock, SOL_SOCKET, SO_SNDTIMEO, &timeout, sizeof timeout);
  // Each input from another loopback address (127.1.x.y): the tens of thousands of connections
  // of a run leave as many in TIME_WAIT, which from one address would use up its ephemeral
  // ports within seconds and make connect() fail (EADDRNOTAVAIL).
  static std::uint32_t next_source = 0;
  const std::uint32_t n = next_source++ % (250 * 250);
  sockaddr_in source{};
  source.sin_family = AF_INET;
  source.sin_addr.s_addr = htonl((127u << 24) | (1u << 16) | ((n / 250) << 8) | (n % 250 + 1));
  if (::bind(sock, reinterpret_cast<sockaddr*>(&source), sizeof source) != 0) {
    ::close(sock);
    return 0;
  }
  // libFuzzer's timers interrupt system calls (EINTR): such an input is skipped or the call
  // repeated, never taken for the gateway's failure.
  if (::connect(sock, reinterpret_cast<sockaddr*>(&address), sizeof address) != 0) {
    const int error = errno;
    ::close(sock);
    if (error == EINTR) return 0;
    std::fprintf(stderr, "connect to the gateway failed: %s\n", std::strerror(error));
    __builtin_trap();
  }
  std::size_t sent = 0;
  while (sent < size) {
    const ssize_t n = ::send(sock, data + sent, size - sent, MSG_NOSIGNAL);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) break;
    sent += static_cast<std::size_t>(n);
  }
  ::shutdown(sock, SHUT_WR);
  std::string reply;
  char buffer[8192];
  for (;;) {
    const ssize_t n = ::recv(sock, buffer, sizeof buffer, 0);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) break;
    reply.append(buffer, static_cast<std::size_t>(n));
    if (reply.size() > (8u << 20)) break;
  }
  ::close(sock);
  if (!reply.empty() && reply.rfind("HTTP/1.", 0) != 0) __builtin_trap();
  // The secret reached the reply from the file, not echoed from the request (errors quote it).
  const std::string_view request(reinterpret_cast<const char*>(data), size);
  if (reply.find(kSecret) != std::string::npos && request.find(kSecret) == std::string_view::npos) __builtin_trap();
  return 0;
}
