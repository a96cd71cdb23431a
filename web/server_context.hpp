#pragma once
// What every connection needs, shared by the listener and its sessions.

#include <atomic>
#include <boost/asio/any_io_executor.hpp>
#include <boost/asio/ip/address.hpp>
#include <boost/asio/ssl/context.hpp>

#include "web/broadcaster.hpp"
#include "web/request_guard.hpp"
#include "web/router.hpp"
#include "web/server.hpp"

namespace jointrig::web {

struct ServerContext {
  ServerOptions options;
  const Router& router;
  const Authenticator& auth;
  Broadcaster& broadcaster;
  ConnectionLimiter& connections;
  AuthThrottle& auth_throttle;
  boost::asio::ip::address bound;  ///< the address listened on (set by HttpServer::start)
  /// Where the handlers of each lane run (set by HttpServer::start).
  boost::asio::any_io_executor work, estop, urgent, analysis;
  std::atomic<std::size_t>* analysis_in_flight = nullptr;  ///< analyses taken, <= concurrency
  /// The TLS context when http.tls_cert is set (every connection is then TLS), else null.
  boost::asio::ssl::context* tls = nullptr;
};

}  // namespace jointrig::web
