#pragma once
// One WebSocket client of /api/v1/stream, over plain TCP or TLS. Outgoing messages wait in a
// bounded queue; when the client is too slow, the oldest message is dropped and counted.
// Incoming messages are ignored, and one above the inbound limit (a few KiB) closes the
// connection. The upgrade was screened (Host, Origin, token) by the HttpSession; its connection
// slot moves here.

#include <boost/beast/core.hpp>
#include <boost/beast/ssl.hpp>
#include <boost/beast/websocket.hpp>
#include <boost/beast/websocket/ssl.hpp>
#include <deque>
#include <memory>
#include <string>

#include "web/broadcaster.hpp"
#include "web/request_guard.hpp"

namespace jointrig::web {

/// What the Broadcaster holds: a session whatever its transport.
class WebsocketSession : public std::enable_shared_from_this<WebsocketSession> {
 public:
  static constexpr std::size_t kMaxQueued = 256;

  virtual ~WebsocketSession();
  WebsocketSession(const WebsocketSession&) = delete;
  WebsocketSession& operator=(const WebsocketSession&) = delete;

  /// Queues a message; thread-safe (posts to this session's strand).
  virtual void send(std::shared_ptr<const std::string> message) = 0;

 protected:
  WebsocketSession(Broadcaster& broadcaster, ConnectionLimiter::Slot slot)
      : broadcaster_(broadcaster), slot_(std::move(slot)) {}
  void joined();

  Broadcaster& broadcaster_;
  ConnectionLimiter::Slot slot_;
  std::deque<std::shared_ptr<const std::string>> queue_;

 private:
  bool joined_ = false;
};

/// Stream: boost::beast::tcp_stream or boost::beast::ssl_stream<boost::beast::tcp_stream> (the
/// TLS handshake done).
template <class Stream>
class WebsocketSessionOver final : public WebsocketSession {
 public:
  WebsocketSessionOver(Stream&& stream, Broadcaster& broadcaster, std::size_t inbound_limit_bytes,
                       ConnectionLimiter::Slot slot)
      : WebsocketSession(broadcaster, std::move(slot)),
        ws_(std::move(stream)),
        inbound_limit_bytes_(inbound_limit_bytes) {}

  template <class Request>
  void run(Request request) {
    namespace websocket = boost::beast::websocket;
    ws_.set_option(websocket::stream_base::timeout::suggested(boost::beast::role_type::server));
    ws_.set_option(websocket::stream_base::decorator([](websocket::response_type& res) {
      res.set(boost::beast::http::field::server, "jointrigd");
      for (const auto& [k, v] : security_headers()) res.set(k, v);
    }));
    ws_.read_message_max(inbound_limit_bytes_);
    ws_.async_accept(request,
                     boost::beast::bind_front_handler(&WebsocketSessionOver::on_accept, self()));
  }

  void send(std::shared_ptr<const std::string> message) override;

 private:
  std::shared_ptr<WebsocketSessionOver> self() {
    return std::static_pointer_cast<WebsocketSessionOver>(shared_from_this());
  }
  void on_accept(boost::beast::error_code ec);
  void do_read();
  void on_read(boost::beast::error_code ec, std::size_t bytes);
  void on_send(std::shared_ptr<const std::string> message);
  void on_write(boost::beast::error_code ec, std::size_t bytes);

  boost::beast::websocket::stream<Stream> ws_;
  boost::beast::flat_buffer buffer_;
  std::size_t inbound_limit_bytes_;
};

extern template class WebsocketSessionOver<boost::beast::tcp_stream>;
extern template class WebsocketSessionOver<boost::beast::ssl_stream<boost::beast::tcp_stream>>;

}  // namespace jointrig::web
