#pragma once
// What every connection needs, shared by the listener and its sessions.

#include "web/broadcaster.hpp"
#include "web/router.hpp"
#include "web/server.hpp"

namespace jointrig::web {

struct ServerContext {
  ServerOptions options;
  const Router& router;
  const Authenticator& auth;
  Broadcaster& broadcaster;
};

}  // namespace jointrig::web
