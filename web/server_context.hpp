#pragma once
// What every connection needs, shared by the listener and its sessions.

#include <boost/asio/ip/address.hpp>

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
};

}  // namespace jointrig::web
