#include "web/websocket_session.hpp"

#include <boost/asio/dispatch.hpp>
#include <boost/asio/post.hpp>

namespace jointrig::web {

namespace beast = boost::beast;

WebsocketSession::~WebsocketSession() {
  if (joined_) broadcaster_.leave(this);
}

void WebsocketSession::joined() {
  joined_ = true;
  broadcaster_.join(this);
}

template <class Stream>
void WebsocketSessionOver<Stream>::on_accept(beast::error_code ec) {
  if (ec) return;
  joined();
  do_read();
}

template <class Stream>
void WebsocketSessionOver<Stream>::do_read() {
  ws_.async_read(buffer_, beast::bind_front_handler(&WebsocketSessionOver::on_read, self()));
}

template <class Stream>
void WebsocketSessionOver<Stream>::on_read(beast::error_code ec, std::size_t /*bytes*/) {
  // Closed or failed (a message above the limit fails with message_too_big and closes): the
  // session ends when the last handler returns.
  if (ec) return;
  buffer_.consume(buffer_.size());
  do_read();
}

template <class Stream>
void WebsocketSessionOver<Stream>::send(std::shared_ptr<const std::string> message) {
  boost::asio::post(ws_.get_executor(), beast::bind_front_handler(&WebsocketSessionOver::on_send,
                                                                  self(), std::move(message)));
}

template <class Stream>
void WebsocketSessionOver<Stream>::on_send(std::shared_ptr<const std::string> message) {
  if (queue_.size() >= kMaxQueued) {
    // Keep the one being written (front); drop the oldest waiting one.
    queue_.erase(queue_.begin() + 1);
    broadcaster_.count_drop();
  }
  queue_.push_back(std::move(message));
  if (queue_.size() > 1) return;  // a write is in flight
  ws_.text(true);
  ws_.async_write(boost::asio::buffer(*queue_.front()),
                  beast::bind_front_handler(&WebsocketSessionOver::on_write, self()));
}

template <class Stream>
void WebsocketSessionOver<Stream>::on_write(beast::error_code ec, std::size_t /*bytes*/) {
  if (ec) return;
  queue_.pop_front();
  if (queue_.empty()) return;
  ws_.async_write(boost::asio::buffer(*queue_.front()),
                  beast::bind_front_handler(&WebsocketSessionOver::on_write, self()));
}

template class WebsocketSessionOver<beast::tcp_stream>;
template class WebsocketSessionOver<beast::ssl_stream<beast::tcp_stream>>;

}  // namespace jointrig::web
