#pragma once
// One WebSocket client of /api/v1/stream. Outgoing messages wait in a bounded queue; when the
// client is too slow, the oldest message is dropped and counted. Incoming messages are ignored.

#include <boost/beast/core.hpp>
#include <boost/beast/websocket.hpp>
#include <deque>
#include <memory>
#include <string>

#include "web/broadcaster.hpp"

namespace jointrig::web {

class WebsocketSession : public std::enable_shared_from_this<WebsocketSession> {
 public:
  static constexpr std::size_t kMaxQueued = 256;

  WebsocketSession(boost::beast::tcp_stream&& stream, Broadcaster& broadcaster);
  ~WebsocketSession();

  template <class Request>
  void run(Request request) {
    ws_.set_option(
        boost::beast::websocket::stream_base::timeout::suggested(boost::beast::role_type::server));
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
  std::deque<std::shared_ptr<const std::string>> queue_;
  bool joined_ = false;
};

}  // namespace jointrig::web
