#pragma once
// The HTTP/1.1 and WebSocket server: Boost.Beast on Asio threads of its own (never the tick).
// One strand per connection, a body size limit, a read timeout, and static files that cannot be
// reached outside their folder. /api/... goes to the Router, /api/v1/stream upgrades to a
// WebSocket fed by the Broadcaster, everything else is a static file.
//
// Each request's header is read and screened before its body (web/request_guard.hpp): Host
// against the bound address and the configured names (DNS rebinding), Origin on every mutating
// request and on the WebSocket upgrade (cross-site requests), Content-Type application/json on
// every body, then the bearer token, with a per-address back-off after failed authentications.
// Connections are capped in total and per client address; every answer carries the security
// headers (CSP, X-Frame-Options, nosniff, Referrer-Policy). No exception of a handler ends the
// process: it becomes a 500 with the JSON error body.
//
// Handlers never run on the I/O threads: each route names its lane (web/router.hpp). The e-stop
// has a thread of its own, abort and health another, analysis a bounded pool that answers 503
// with Retry-After when full, everything else the work threads. So no request a caller can send
// (eight parallel 5000-point analyses, a large download) delays an e-stop. The CPU is shared the
// same way: the analysis threads run SCHED_IDLE (nice 19 where that is refused), the e-stop's
// thread SCHED_FIFO 1 (below any loop priority, as the control socket's), the urgent and I/O
// threads at nice -10 where permitted (CAP_SYS_NICE or RLIMIT_NICE, else nice 0 with a
// warning), the work threads at nice 0. Threads are named http-io, http-work, http-estop,
// http-urgent and http-analysis.

#include <boost/asio/io_context.hpp>
#include <chrono>
#include <cstdint>
#include <filesystem>
#include <memory>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include "web/auth.hpp"
#include "web/broadcaster.hpp"
#include "web/router.hpp"

namespace jointrig::web {

struct ServerOptions {
  std::string address = "127.0.0.1";
  std::uint16_t port = 8080;  ///< 0 picks a free port (see HttpServer::port())
  std::size_t body_limit_bytes = 1 << 20;
  std::chrono::seconds read_timeout{15};
  /// A write that makes no progress for this long drops the client: each slice of a response
  /// (64 kB) must be taken within it, so a slow reader that keeps reading is served to the end
  /// and one that stopped is cut off.
  std::chrono::seconds write_timeout{15};
  std::filesystem::path static_dir;  ///< served at "/"; empty: no static files
  /// Further folders served under a URL prefix, e.g. {"/vendor/uplot/", node_modules/uplot/dist}.
  std::vector<std::pair<std::string, std::filesystem::path>> static_mounts;
  /// TLS: the certificate chain and the private key (PEM files). Both or neither; when set,
  /// every connection is HTTPS/WSS. Checked by start(), whose error names the field and file.
  std::filesystem::path tls_cert, tls_key;
  /// Serve plain HTTP on a non-loopback address anyway (bearer tokens then cross the network
  /// readable); start() logs a warning. Without it such an address needs tls_cert and tls_key.
  bool insecure_plaintext = false;
  int threads = 2;  ///< I/O threads: they read, screen and route, and run no handler
  /// Threads that run the handlers of Lane::work (listing, experiments, samples, tokens, ...).
  int work_threads = 2;
  /// Threads of Lane::urgent (abort, health). The e-stop (Lane::estop) has one more of its own,
  /// so that a flood of health requests or an abort on a slow store cannot delay it.
  int urgent_threads = 1;
  /// Analysis requests computed at once (the pool's threads, SCHED_IDLE); one more
  /// is refused with 503 and Retry-After.
  std::size_t analysis_concurrency = 2;
  std::chrono::seconds analysis_retry_after{1};  ///< the Retry-After of that 503
  /// Host names accepted in the Host header besides IP literals of the bound address (any IP
  /// literal when bound to 0.0.0.0 or ::) and "localhost" (on a loopback or any-address bind).
  std::vector<std::string> host_names;
  /// Origins ("scheme://host[:port]") besides the server's own that may send mutating requests
  /// and open the stream.
  std::vector<std::string> allowed_origins;
  /// Each connection's kernel send buffer (SO_SNDBUF; Linux doubles it) [bytes]. It bounds how
  /// much one send call copies: an I/O thread writing a 9 MB answer in one call spent up to 13 ms
  /// in the kernel without a preemption point, and an e-stop thread waiting for that core with it
  /// (scripts/bench-estop, README "E-stop under an analysis flood"). 0 keeps the kernel's
  /// autotuned buffer.
  int send_buffer_bytes = 256 * 1024;
  std::size_t max_connections = 256;                 ///< open connections in total (WebSockets too)
  std::size_t max_connections_per_client = 32;       ///< open connections per client IP address
  std::size_t websocket_message_limit_bytes = 4096;  ///< inbound; the server ignores input
  /// Failed authentications from one address within `auth_failure_window` that block it.
  unsigned auth_failures_allowed = 10;
  std::chrono::seconds auth_failure_window{60};
  std::chrono::seconds auth_block_initial{1};  ///< the first block; doubles with each further one
  std::chrono::seconds auth_block_max{300};
  std::chrono::milliseconds accept_retry{100};  ///< wait after accept() fails (EMFILE, ENFILE)
};

class HttpServer {
 public:
  HttpServer(ServerOptions options, const Router& router, const Authenticator& auth,
             Broadcaster& broadcaster);
  ~HttpServer();
  HttpServer(const HttpServer&) = delete;
  HttpServer& operator=(const HttpServer&) = delete;

  /// Binds and starts the threads. Throws std::runtime_error when the address cannot be bound;
  /// when it is not a loopback address and the authenticator is not in AuthMode::tokens, or it
  /// is served without TLS and without insecure_plaintext; when a TLS file cannot be used.
  void start();
  void stop();
  [[nodiscard]] std::uint16_t port() const { return bound_port_; }
  /// Whether connections are TLS ("https", "wss"); valid after start().
  [[nodiscard]] bool tls() const { return tls_; }

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
  std::uint16_t bound_port_ = 0;
  bool tls_ = false;
};

}  // namespace jointrig::web
