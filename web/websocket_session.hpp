#pragma once
// One WebSocket client of /api/v1/stream. Outgoing messages wait in a bounded queue; when the
// client is too slow, the oldest message is dropped and counted. Incoming messages are ignored,
// and one above the inbound limit (a few KiB) closes the connection. The upgrade was screened
// (Host, Origin, token) by the HttpSession; its connection slot moves here.

#include <boost/beast/core.hpp>
#include <boost/beast/websocket.hpp>
#include <deque>
#include <memory>
#include <string>

#include "web/broadcaster.hpp"
#include "web/request_guard.hpp"

namespace jointrig::web {

class WebsocketSession : public std::enable_shared_from_this<WebsocketSession> {
 public:
  static constexpr std::size_t kMaxQueued = 256;

  WebsocketSession(boost::beast::tcp_stream&& stream, Broadcaster& broadcaster,
                   std::size_t inbound_limit_bytes, ConnectionLimiter::Slot slot);
  ~WebsocketSession();

  template <class Request>
  void run(Request request) {
    namespace websocket = boost::beast::websocket;
    ws_.set_option(websocket::stream_base::timeout::suggested(boost::beast::role_type::server));
    ws_.set_option(websocket::stream_base::decorator([](websocket::response_type& res) {
      res.set(boost::beast::http::field::server, "jointrigd");
      for (const auto& [k, v] : security_headers()) res.set(k, v);
    }));
    ws_.read_message_max(inbound_limit_bytes_);
    ws_.async_accept(request, boost::beast::bind_front_handler(&WebsocketSession::on_accept,
                                                               shared_from_this()));
  }

  /// Queues a message; thread-safe (posts to this session's strand).
  void send(std::shared_ptr<const std::string> message);

 private:
  void on_accept(boost::beast::error_code ec);
  void do_read();
  void on_read(boost::beast::error_code ec, std::size_t bytes);
  void on_send(std::shared_ptr<const std::string> message);
  void on_write(boost::beast::error_code ec, std::size_t bytes);

  boost::beast::websocket::stream<boost::beast::tcp_stream> ws_;
  boost::beast::flat_buffer buffer_;
  Broadcaster& broadcaster_;
  std::size_t inbound_limit_bytes_;
  ConnectionLimiter::Slot slot_;
  std::deque<std::shared_ptr<const std::string>> queue_;
  bool joined_ = false;
};

}  // namespace jointrig::web
