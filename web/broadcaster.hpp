#pragma once
// Fans messages out to every live WebSocket session (the Beast chat-multi example's
// shared_state). publish() may be called from any non-real-time thread; each session keeps a
// bounded queue and drops its oldest message when a slow client falls behind.

#include <atomic>
#include <memory>
#include <mutex>
#include <string>
#include <unordered_set>

namespace jointrig::web {

class WebsocketSession;

class Broadcaster {
 public:
  void join(WebsocketSession* session);
  void leave(WebsocketSession* session);
  /// Sends `text` to every session.
  void publish(const std::string& text);
  [[nodiscard]] std::size_t sessions() const;
  [[nodiscard]] std::uint64_t dropped() const { return dropped_.load(); }
  void count_drop() { dropped_.fetch_add(1); }

 private:
  mutable std::mutex mutex_;
  std::unordered_set<WebsocketSession*> sessions_;
  std::atomic<std::uint64_t> dropped_{0};
};

}  // namespace jointrig::web
