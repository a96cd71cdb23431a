#pragma once
// The HTTP/1.1 and WebSocket server: Boost.Beast on Asio threads of its own (never the tick).
// One strand per connection, a body size limit, a read timeout, and static files that cannot be
// reached outside their folder. /api/... goes to the Router, /api/v1/stream upgrades to a
// WebSocket fed by the Broadcaster, everything else is a static file.

#include <boost/asio/io_context.hpp>
#include <chrono>
#include <cstdint>
#include <filesystem>
#include <memory>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include "web/broadcaster.hpp"
#include "web/router.hpp"

namespace jointrig::web {

struct ServerOptions {
  std::string address = "127.0.0.1";
  std::uint16_t port = 8080;  ///< 0 picks a free port (see HttpServer::port())
  std::size_t body_limit_bytes = 1 << 20;
  std::chrono::seconds read_timeout{15};
  std::filesystem::path static_dir;  ///< served at "/"; empty: no static files
  /// Further folders served under a URL prefix, e.g. {"/vendor/uplot/", node_modules/uplot/dist}.
  std::vector<std::pair<std::string, std::filesystem::path>> static_mounts;
  int threads = 2;
};

/// Who the caller is. With no tokens configured (loopback only), every caller is an admin.
class Authenticator {
 public:
  virtual ~Authenticator() = default;
  struct Identity {
    Role role;
    std::string name;
  };
  /// True once at least one token exists.
  [[nodiscard]] virtual bool tokens_configured() const = 0;
  /// The identity of a bearer token, or nullopt if unknown.
  [[nodiscard]] virtual std::optional<Identity> verify(const std::string& token) const = 0;
};

class HttpServer {
 public:
  HttpServer(ServerOptions options, const Router& router, const Authenticator& auth,
             Broadcaster& broadcaster);
  ~HttpServer();
  HttpServer(const HttpServer&) = delete;
  HttpServer& operator=(const HttpServer&) = delete;

  /// Binds and starts the threads. Throws std::runtime_error when the address cannot be bound,
  /// or when it is not a loopback address and no tokens are configured.
  void start();
  void stop();
  [[nodiscard]] std::uint16_t port() const { return bound_port_; }

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
  std::uint16_t bound_port_ = 0;
};

}  // namespace jointrig::web
