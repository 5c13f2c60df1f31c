#include "server/api/rest_gateway.h"

#include <openssl/ssl.h>
#include <spdlog/spdlog.h>
#include <sys/resource.h>

#include <boost/asio/ip/tcp.hpp>
#include <boost/asio/post.hpp>
#include <boost/asio/ssl.hpp>
#include <boost/asio/steady_timer.hpp>
#include <boost/asio/strand.hpp>
#include <boost/asio/thread_pool.hpp>
#include <boost/beast/core.hpp>
#include <boost/beast/http.hpp>
#include <boost/beast/ssl.hpp>
#include <chrono>
#include <condition_variable>
#include <list>
#include <map>
#include <mutex>
#include <optional>
#include <stdexcept>
#include <thread>
#include <vector>

#include "server/api/http_compression.h"
#include "server/api/rest_handler.h"

namespace orbitlab::server {

namespace beast = boost::beast;
namespace http = boost::beast::http;
namespace net = boost::asio;
using tcp = net::ip::tcp;
using Clock = std::chrono::steady_clock;

namespace {

constexpr std::size_t kHeaderLimit = 16 * 1024;   // larger heads get 431
constexpr std::size_t kReadBufferLimit = 64 * 1024;
// A stream is pulled again at once after a large piece (a reader catching up), otherwise after a
// wait that doubles from the first to the longest while nothing comes: live news arrives within
// a quarter of a second, and a hundred watchers of a running job cost a few pulls a second each.
constexpr std::size_t kLargePiece = 64 * 1024;
constexpr auto kFirstPollWait = std::chrono::milliseconds(50);
constexpr auto kLongestPollWait = std::chrono::milliseconds(250);
constexpr auto kLingerTimeout = std::chrono::seconds(2);              // after a closing response
constexpr unsigned kIoThreads = 2;

std::chrono::milliseconds duration_of(double seconds) {
  return std::chrono::milliseconds(static_cast<long long>(seconds * 1000.0));
}

// Connections per remote address and in all; a ticket gives its place back when destroyed.
class ConnectionCaps {
 public:
  ConnectionCaps(std::size_t total, std::size_t per_address) : total_cap_(total), per_address_cap_(per_address) {}

  class Ticket {
   public:
    Ticket(ConnectionCaps* caps, std::string address) : caps_(caps), address_(std::move(address)) {}
    Ticket(Ticket&& other) noexcept : caps_(std::exchange(other.caps_, nullptr)), address_(std::move(other.address_)) {}
    Ticket& operator=(Ticket&&) = delete;
    ~Ticket() {
      if (caps_) caps_->release(address_);
    }

   private:
    ConnectionCaps* caps_;
    std::string address_;
  };

  // A ticket, or nullopt with the reason when a cap is reached.
  std::optional<Ticket> admit(const std::string& address, std::string& refusal) {
    std::lock_guard lock(mutex_);
    if (total_ >= total_cap_) {
      refusal = "the server holds its maximum of " + std::to_string(total_cap_) + " connections (--max-connections)";
      return std::nullopt;
    }
    std::size_t& mine = per_address_[address];
    if (mine >= per_address_cap_) {
      refusal = address + " holds " + std::to_string(mine) +
                " connections, the most one client may (--max-connections-per-client)";
      return std::nullopt;
    }
    ++mine;
    ++total_;
    return Ticket(this, address);
  }

 private:
  void release(const std::string& address) {
    std::lock_guard lock(mutex_);
    --total_;
    const auto it = per_address_.find(address);
    if (it != per_address_.end() && --it->second == 0) per_address_.erase(it);
  }

  std::mutex mutex_;
  std::size_t total_cap_;
  std::size_t per_address_cap_;
  std::size_t total_ = 0;
  std::map<std::string, std::size_t> per_address_;
};

// What a connection needs to abort at shutdown, whatever its stream type.
class LiveConnection {
 public:
  virtual ~LiveConnection() = default;
  virtual void abort() = 0;  // only when no I/O thread runs
};

HttpRequest request_of(http::request<http::string_body>&& req) {
  HttpRequest request = HttpRequest::from_target(std::string(req.method_string()), req.target());
  for (const auto& field : req) request.headers.emplace(std::string(field.name_string()), std::string(field.value()));
  request.body = std::move(req.body());
  return request;
}

// --max-connections, kept below the open-files limit (the store, gRPC and logs need some too): past
// it accept() would fail and the front could not even answer 503.
std::size_t connection_cap(std::size_t configured) {
  rlimit files{};
  if (getrlimit(RLIMIT_NOFILE, &files) != 0 || files.rlim_cur == RLIM_INFINITY) return configured;
  const std::size_t reserve = 256;
  const std::size_t usable = files.rlim_cur > 2 * reserve ? files.rlim_cur - reserve : files.rlim_cur / 2;
  if (usable < configured) {
    spdlog::info("HTTP connections capped at {} by the open-files limit ({})", usable, files.rlim_cur);
  }
  return std::min(configured, usable);
}

}  // namespace

struct RestGateway::Front {
  Front(JobManager& manager, const PresetCatalog& presets, Metrics& metrics, Authenticator& auth,
        const ServerConfig& config);

  void accept();
  void on_accept(beast::error_code ec, tcp::socket socket);
  template <class Stream>
  void start_connection(Stream stream, std::optional<ConnectionCaps::Ticket> ticket, std::string refusal);
  HttpResponse handle(const HttpRequest& request) const;
  void record(const std::string& method, const std::string& path, int status, Clock::time_point started);
  void register_connection(const std::shared_ptr<LiveConnection>& connection);
  void stop();

  RestHandler handler;
  Metrics& metrics;
  const ServerConfig& config;
  std::optional<net::ssl::context> tls;
  ConnectionCaps caps;
  std::mutex live_mutex;
  std::list<std::weak_ptr<LiveConnection>> live;  // pruned as connections come and go
  net::thread_pool handler_threads;
  net::io_context io;
  tcp::acceptor acceptor{io};
  net::steady_timer accept_retry{io};
  std::atomic<bool> stopping{false};
  std::mutex serve_mutex;
  std::condition_variable served;
  bool serving = false;
};

namespace {

// One HTTP/1.1 connection over `Stream` (beast::tcp_stream, or an ssl_stream over one). Its
// handlers run on the connection's strand; the RestHandler runs on the handler threads.
template <class Stream>
class Connection : public LiveConnection, public std::enable_shared_from_this<Connection<Stream>> {
 public:
  Connection(RestGateway::Front& front, Stream stream, std::optional<ConnectionCaps::Ticket> ticket,
             std::string refusal)
      : front_(front),
        stream_(std::move(stream)),
        ticket_(std::move(ticket)),
        refusal_(std::move(refusal)),
        buffer_(kReadBufferLimit),
        poll_timer_(stream_.get_executor()),
        request_deadline_(stream_.get_executor()) {}

  void start() {
    if constexpr (kTls) {
      lowest().expires_after(duration_of(front_.config.http_header_timeout_s));
      stream_.async_handshake(net::ssl::stream_base::server,
                              [self = this->shared_from_this()](beast::error_code ec) { self->on_handshake(ec); });
    } else {
      on_handshake({});
    }
  }

  void abort() override {
    beast::error_code ignored;
    lowest().socket().close(ignored);
    // Pending waits hold the connection: end them so it is freed now.
    request_deadline_.cancel();
    poll_timer_.cancel();
  }

 private:
  static constexpr bool kTls = !std::is_same_v<Stream, beast::tcp_stream>;

  beast::tcp_stream& lowest() { return beast::get_lowest_layer(stream_); }

  void on_handshake(beast::error_code ec) {
    if (ec) return abort();
    if (!refusal_.empty()) {
      keep_alive_ = false;
      return respond(error_response(503, "UNAVAILABLE", refusal_));
    }
    wait_for_request();
  }

  // The idle wait: bytes of the next request may already be buffered (pipelining).
  void wait_for_request() {
    if (buffer_.size() > 0) return read_head();
    lowest().expires_after(duration_of(front_.config.http_idle_timeout_s));
    stream_.async_read_some(buffer_.prepare(4096),
                            [self = this->shared_from_this()](beast::error_code ec, std::size_t n) {
                              if (ec) return self->abort();  // idle timeout, or the client left
                              self->buffer_.commit(n);
                              self->read_head();
                            });
  }

  void read_head() {
    parser_.emplace();
    parser_->header_limit(kHeaderLimit);
    parser_->body_limit(front_.config.max_body_bytes);
    arm_request_deadline(front_.config.http_header_timeout_s);
    http::async_read_header(stream_, buffer_, *parser_,
                            [self = this->shared_from_this()](beast::error_code ec, std::size_t) { self->on_head(ec); });
  }

  // The stream's own expiry closes the socket, which leaves no way to answer 408; a request's
  // deadline is this timer instead, which cancels the read.
  void arm_request_deadline(double seconds) {
    lowest().expires_never();
    deadline_passed_ = false;
    request_deadline_.expires_after(duration_of(seconds));
    request_deadline_.async_wait([self = this->shared_from_this()](beast::error_code ec) {
      if (ec) return;  // cancelled: the read finished first
      self->deadline_passed_ = true;
      beast::error_code ignored;
      self->lowest().socket().cancel(ignored);
    });
  }

  void on_head(beast::error_code ec) {
    request_deadline_.cancel();
    if (ec) return refuse_frame(ec, Part::kHead);
    auto& head = parser_->get();
    if (const auto length = parser_->content_length(); length && *length > front_.config.max_body_bytes) {
      return refuse_frame(http::error::body_limit, Part::kBody);
    }
    if (parser_->is_done()) return dispatch();
    if (beast::iequals(head[http::field::expect], "100-continue")) {
      lowest().expires_after(duration_of(front_.config.http_send_timeout_s));
      net::async_write(stream_, net::buffer(kContinue, sizeof kContinue - 1),
                       [self = this->shared_from_this()](beast::error_code ec, std::size_t) {
                         if (ec) return self->abort();
                         self->read_body();
                       });
      return;
    }
    read_body();
  }

  void read_body() {
    arm_request_deadline(front_.config.http_body_timeout_s);
    http::async_read(stream_, buffer_, *parser_, [self = this->shared_from_this()](beast::error_code ec, std::size_t) {
      self->request_deadline_.cancel();
      if (ec) return self->refuse_frame(ec, Part::kBody);
      self->dispatch();
    });
  }

  // A request that cannot be read to its end: answered when the client can still hear it, and
  // the connection closed (its framing can no longer be trusted).
  enum class Part { kHead, kBody };
  void refuse_frame(beast::error_code ec, Part part) {
    if (deadline_passed_) ec = beast::error::timeout;
    if (ec == http::error::end_of_stream || ec == net::error::eof || ec == net::error::connection_reset ||
        ec == net::error::operation_aborted || ec == net::ssl::error::stream_truncated) {
      return abort();
    }
    keep_alive_ = false;
    method_.clear();
    if (ec == beast::error::timeout) {
      return respond(error_response(408, "DEADLINE_EXCEEDED",
                                    part == Part::kHead ? "request head not received in time (--http-header-timeout-s)"
                                                        : "request body not received in time (--http-body-timeout-s)"));
    }
    if (ec == http::error::body_limit) {
      return respond(error_response(413, "INVALID_ARGUMENT",
                                    "request body too large (at most " + std::to_string(front_.config.max_body_bytes) +
                                        " bytes, --max-body-bytes)"));
    }
    if (ec == http::error::header_limit || ec == http::error::buffer_overflow) {
      return respond(error_response(431, "INVALID_ARGUMENT", "request head too large"));
    }
    respond(error_response(400, "INVALID_ARGUMENT", "malformed HTTP request: " + ec.message()));
  }

  void dispatch() {
    http::request<http::string_body> req = parser_->release();
    parser_.reset();
    keep_alive_ = req.keep_alive();
    version_ = req.version();
    head_only_ = req.method() == http::verb::head;
    method_ = std::string(req.method_string());
    started_ = Clock::now();
    auto request = std::make_shared<HttpRequest>(request_of(std::move(req)));
    path_ = request->path;
    net::post(front_.handler_threads, [self = this->shared_from_this(), request] {
      auto response = std::make_shared<HttpResponse>(self->front_.handle(*request));
      gzip_response(*request, *response, self->front_.config.http_gzip_level);
      net::post(self->stream_.get_executor(), [self, response] { self->respond(std::move(*response)); });
    });
  }

  // Runs on the strand.
  void respond(HttpResponse&& answer) {
    if (front_.stopping) keep_alive_ = false;
    status_ = answer.status;
    if (answer.producer) return start_stream(std::move(answer));
    whole_.emplace(static_cast<http::status>(answer.status), version_);
    fill_head(*whole_, answer);
    whole_->body() = std::move(answer.body);
    whole_->prepare_payload();
    if (head_only_) whole_->body().clear();  // HEAD: the length of the GET, no body
    serializer_.emplace(*whole_);
    write_some();
  }

  template <class Message>
  void fill_head(Message& message, const HttpResponse& answer) {
    for (const auto& [name, value] : answer.headers) message.insert(name, value);
    if (!answer.content_type.empty()) message.set(http::field::content_type, answer.content_type);
    message.set(http::field::server, "orbitlab");
    message.keep_alive(keep_alive_);
  }

  // A whole body is written piece by piece, so the send deadline counts from the last progress,
  // not from the start of a large download.
  void write_some() {
    lowest().expires_after(duration_of(front_.config.http_send_timeout_s));
    http::async_write_some(stream_, *serializer_, [self = this->shared_from_this()](beast::error_code ec, std::size_t) {
      if (ec) return self->abort();
      if (!self->serializer_->is_done()) return self->write_some();
      self->serializer_.reset();
      self->whole_.reset();
      self->on_response_written();
    });
  }

  // A streamed body: chunked (HTTP/1.1) or until close (HTTP/1.0).
  void start_stream(HttpResponse&& answer) {
    producer_ = std::move(answer.producer);
    chunked_ = version_ >= 11;
    if (!chunked_) keep_alive_ = false;
    stream_head_.emplace(static_cast<http::status>(answer.status), version_);
    fill_head(*stream_head_, answer);
    if (chunked_) stream_head_->chunked(true);
    head_serializer_.emplace(*stream_head_);
    lowest().expires_after(duration_of(front_.config.http_send_timeout_s));
    http::async_write_header(stream_, *head_serializer_,
                             [self = this->shared_from_this()](beast::error_code ec, std::size_t) {
                               if (ec) return self->abort();
                               if (self->head_only_) return self->end_stream();
                               self->pull();
                             });
  }

  // The next piece is asked for only once the previous one is written: a client that does not
  // read holds one piece, never a growing queue.
  void pull() {
    net::post(front_.handler_threads, [self = this->shared_from_this()] {
      auto piece = std::make_shared<std::string>();
      bool more = false;
      bool failed = false;
      if (!self->front_.stopping) {
        try {
          more = self->producer_(*piece);
        } catch (const std::exception& e) {
          spdlog::warn("streamed body of {} broke off: {}", self->path_, e.what());
          failed = true;
        }
      }
      net::post(self->stream_.get_executor(), [self, piece, more, failed] {
        // A body that broke off must not look complete: no last chunk, the connection is cut.
        if (failed) return self->abort();
        self->on_piece(std::move(*piece), more);
      });
    });
  }

  void on_piece(std::string piece, bool more) {
    if (piece.empty()) {
      if (!more) return end_stream();
      poll_wait_ = std::min(kLongestPollWait, poll_wait_ * 2);
      return poll_later();
    }
    piece_ = std::move(piece);
    lowest().expires_after(duration_of(front_.config.http_send_timeout_s));
    const auto written = [self = this->shared_from_this(), more](beast::error_code ec, std::size_t) {
      if (ec) return self->abort();  // the client left or stopped reading
      const bool large = self->piece_.size() >= kLargePiece;
      self->piece_.clear();
      if (!more) return self->end_stream();
      if (large) return self->pull();
      self->poll_wait_ = kFirstPollWait;
      self->poll_later();
    };
    if (chunked_) {
      net::async_write(stream_, http::make_chunk(net::buffer(piece_)), written);
    } else {
      net::async_write(stream_, net::buffer(piece_), written);
    }
  }

  void poll_later() {
    poll_timer_.expires_after(poll_wait_);
    poll_timer_.async_wait([self = this->shared_from_this()](beast::error_code ec) {
      if (ec) return self->abort();
      self->pull();
    });
  }

  void end_stream() {
    producer_ = nullptr;
    if (!chunked_ || head_only_) return on_response_written();
    lowest().expires_after(duration_of(front_.config.http_send_timeout_s));
    net::async_write(stream_, http::make_chunk_last(), [self = this->shared_from_this()](beast::error_code ec, std::size_t) {
      if (ec) return self->abort();
      self->on_response_written();
    });
  }

  void on_response_written() {
    stream_head_.reset();
    head_serializer_.reset();
    if (!method_.empty()) front_.record(method_, path_, status_, started_);
    if (keep_alive_ && !front_.stopping) return wait_for_request();
    linger_close();
  }

  // Closing at once with unread request bytes would make the kernel reset the connection and
  // the client could lose the answer (a 413 sent before the body was read): stop sending, read
  // and drop what still comes for a moment, then close.
  void linger_close() {
    beast::error_code ignored;
    if constexpr (kTls) {
      return abort();
    } else {
      lowest().socket().shutdown(tcp::socket::shutdown_send, ignored);
      lowest().expires_after(kLingerTimeout);
      drain();
    }
  }

  void drain() {
    lowest().async_read_some(net::buffer(drain_buffer_), [self = this->shared_from_this()](beast::error_code ec, std::size_t) {
      if (ec) return self->abort();
      self->drain();
    });
  }

  static constexpr char kContinue[] = "HTTP/1.1 100 Continue\r\n\r\n";

  RestGateway::Front& front_;
  Stream stream_;
  std::optional<ConnectionCaps::Ticket> ticket_;
  std::string refusal_;  // not empty: over a cap, answer 503 and close
  beast::flat_buffer buffer_;
  std::optional<http::request_parser<http::string_body>> parser_;
  // The request being answered.
  bool keep_alive_ = true;
  unsigned version_ = 11;
  bool head_only_ = false;
  std::string method_;
  std::string path_;
  int status_ = 0;
  Clock::time_point started_;
  // The answer being written: whole, or a streamed head and its pieces.
  std::optional<http::response<http::string_body>> whole_;
  std::optional<http::response_serializer<http::string_body>> serializer_;
  std::optional<http::response<http::empty_body>> stream_head_;
  std::optional<http::response_serializer<http::empty_body>> head_serializer_;
  HttpResponse::Producer producer_;
  bool chunked_ = true;
  std::string piece_;
  net::steady_timer poll_timer_;
  std::chrono::milliseconds poll_wait_ = kFirstPollWait / 2;  // the first empty pull doubles it
  net::steady_timer request_deadline_;
  bool deadline_passed_ = false;
  std::array<char, 4096> drain_buffer_{};
};

}  // namespace

RestGateway::Front::Front(JobManager& manager, const PresetCatalog& presets, Metrics& metrics, Authenticator& auth,
                          const ServerConfig& config)
    : handler(manager, presets, metrics, auth, config),
      metrics(metrics),
      config(config),
      caps(connection_cap(config.max_connections), config.max_connections_per_client),
      handler_threads(config.http_threads) {
  if (!config.tls_cert_file.empty()) {
    tls.emplace(net::ssl::context::tls_server);
    tls->set_options(net::ssl::context::default_workarounds | net::ssl::context::no_sslv2 |
                     net::ssl::context::no_sslv3 | net::ssl::context::no_tlsv1 | net::ssl::context::no_tlsv1_1);
    beast::error_code ec;
    tls->use_certificate_chain_file(config.tls_cert_file.string(), ec);
    if (!ec) tls->use_private_key_file(config.tls_key_file.string(), net::ssl::context::pem, ec);
    if (ec || SSL_CTX_check_private_key(tls->native_handle()) != 1) {
      throw std::runtime_error("cannot serve HTTPS with " + config.tls_cert_file.string() + " and " +
                               config.tls_key_file.string() + " (not a matching PEM certificate and key)");
    }
  }
  metrics.describe("orbitlab_http_requests_total", Metrics::Type::kCounter,
                   "HTTP requests, by method, route and status code.");
  metrics.describe_histogram("orbitlab_http_request_seconds", "HTTP request latency (SSE: whole stream), by route.",
                             kRequestLatencyBuckets);
}

HttpResponse RestGateway::Front::handle(const HttpRequest& request) const {
  try {
    return handler.handle(request);
  } catch (const std::exception& e) {  // RestHandler promises not to throw; a transport still answers
    return error_response(500, "INTERNAL", e.what());
  }
}

void RestGateway::Front::record(const std::string& method, const std::string& path, int status,
                                Clock::time_point started) {
  const std::string route = route_label(path);
  metrics.increment("orbitlab_http_requests_total", {{"method", method}, {"route", route}, {"code", std::to_string(status)}});
  metrics.observe("orbitlab_http_request_seconds", {{"route", route}},
                  std::chrono::duration<double>(Clock::now() - started).count());
}

void RestGateway::Front::register_connection(const std::shared_ptr<LiveConnection>& connection) {
  std::lock_guard lock(live_mutex);
  if (live.size() > 64) live.remove_if([](const auto& weak) { return weak.expired(); });
  live.push_back(connection);
}

void RestGateway::Front::accept() {
  acceptor.async_accept(net::make_strand(io), [this](beast::error_code ec, tcp::socket socket) {
    on_accept(ec, std::move(socket));
  });
}

void RestGateway::Front::on_accept(beast::error_code ec, tcp::socket socket) {
  if (stopping || !acceptor.is_open()) return;
  if (ec) {
    // Out of descriptors (EMFILE) and the like: try again shortly instead of spinning.
    spdlog::warn("HTTP accept failed: {}", ec.message());
    accept_retry.expires_after(std::chrono::milliseconds(100));
    accept_retry.async_wait([this](beast::error_code) {
      if (!stopping) accept();
    });
    return;
  }
  beast::error_code ignored;
  socket.set_option(tcp::no_delay(true), ignored);  // #14 item 4: no Nagle wait on kept-alive replies
  const std::string address = socket.remote_endpoint(ignored).address().to_string();
  std::string refusal;
  auto ticket = caps.admit(address, refusal);
  if (!ticket) spdlog::debug("HTTP connection refused: {}", refusal);
  if (tls) {
    start_connection(beast::ssl_stream<beast::tcp_stream>(beast::tcp_stream(std::move(socket)), *tls), std::move(ticket),
                     std::move(refusal));
  } else {
    start_connection(beast::tcp_stream(std::move(socket)), std::move(ticket), std::move(refusal));
  }
  accept();
}

template <class Stream>
void RestGateway::Front::start_connection(Stream stream, std::optional<ConnectionCaps::Ticket> ticket,
                                          std::string refusal) {
  auto connection = std::make_shared<Connection<Stream>>(*this, std::move(stream), std::move(ticket), std::move(refusal));
  register_connection(connection);
  connection->start();
}

void RestGateway::Front::stop() {
  if (stopping.exchange(true)) return;
  handler.stop();
  io.stop();
  {
    std::unique_lock lock(serve_mutex);
    served.wait(lock, [this] { return !serving; });
  }
  handler_threads.stop();
  handler_threads.join();
  // No I/O thread runs now: the sockets can be closed from here.
  beast::error_code ignored;
  acceptor.close(ignored);
  std::lock_guard lock(live_mutex);
  for (const auto& weak : live) {
    if (const auto connection = weak.lock()) connection->abort();
  }
}

RestGateway::RestGateway(JobManager& manager, const PresetCatalog& presets, Metrics& metrics,
                         Authenticator& auth, const ServerConfig& config)
    : front_(std::make_unique<Front>(manager, presets, metrics, auth, config)) {}

RestGateway::~RestGateway() { stop(); }

int RestGateway::bind(const std::string& host, int port) {
  try {
    tcp::resolver resolver(front_->io);
    const auto results = resolver.resolve(host, std::to_string(port), tcp::resolver::passive);
    if (results.empty()) throw std::runtime_error("no address");
    const tcp::endpoint endpoint = *results.begin();
    tcp::acceptor& acceptor = front_->acceptor;
    acceptor.open(endpoint.protocol());
    acceptor.set_option(net::socket_base::reuse_address(true));
    acceptor.bind(endpoint);
    // Bursts of clients (dozens of watchers and scripts at once) must not overflow the backlog.
    acceptor.listen(1024);
    return acceptor.local_endpoint().port();
  } catch (const std::exception& e) {
    throw std::runtime_error("cannot listen for HTTP on " + host + ":" + std::to_string(port) + ": " + e.what());
  }
}

void RestGateway::serve() {
  std::vector<std::thread> io_threads;
  {
    std::lock_guard lock(front_->serve_mutex);
    if (front_->stopping) return;
    front_->serving = true;
    front_->accept();
    for (unsigned i = 0; i < kIoThreads; ++i) io_threads.emplace_back([this] { front_->io.run(); });
  }
  for (auto& thread : io_threads) thread.join();
  {
    std::lock_guard lock(front_->serve_mutex);
    front_->serving = false;
  }
  front_->served.notify_all();
}

void RestGateway::stop() { front_->stop(); }

}  // namespace orbitlab::server
