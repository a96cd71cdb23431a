#include "web/broadcaster.hpp"

#include <vector>

#include "web/websocket_session.hpp"

namespace jointrig::web {

void Broadcaster::join(WebsocketSession* session) {
  const std::lock_guard lock(mutex_);
  sessions_.insert(session);
}

void Broadcaster::leave(WebsocketSession* session) {
  const std::lock_guard lock(mutex_);
  sessions_.erase(session);
}

std::size_t Broadcaster::sessions() const {
  const std::lock_guard lock(mutex_);
  return sessions_.size();
}

void Broadcaster::publish(const std::string& text) {
  const auto message = std::make_shared<const std::string>(text);
  // Take strong references under the lock, send outside it (a session may be leaving).
  std::vector<std::weak_ptr<WebsocketSession>> targets;
  {
    const std::lock_guard lock(mutex_);
    targets.reserve(sessions_.size());
    for (auto* s : sessions_) targets.push_back(s->weak_from_this());
  }
  for (const auto& w : targets) {
    if (auto s = w.lock()) s->send(message);
  }
}

}  // namespace jointrig::web
