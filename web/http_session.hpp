#pragma once
// One HTTP connection: reads requests with a body limit and a read timeout, authenticates the
// bearer token, answers from the Router or the static folder, and hands /api/v1/stream upgrades
// to a WebsocketSession. Follows Beast's advanced_server example.

#include <boost/beast/core.hpp>
#include <boost/beast/http.hpp>
#include <memory>
#include <optional>

#include "web/server_context.hpp"
#include "web/static_files.hpp"

namespace jointrig::web {

class HttpSession : public std::enable_shared_from_this<HttpSession> {
 public:
  HttpSession(boost::asio::ip::tcp::socket&& socket, const ServerContext& ctx);
  void run();

 private:
  void do_read();
  void on_read(boost::beast::error_code ec, std::size_t bytes);
  void send(boost::beast::http::response<boost::beast::http::string_body> res);
  void on_write(bool close, boost::beast::error_code ec, std::size_t bytes);
  void do_close();
  [[nodiscard]] std::optional<StaticFile> find_static(const std::string& path) const;

  boost::beast::tcp_stream stream_;
  boost::beast::flat_buffer buffer_;
  const ServerContext& ctx_;
  std::optional<boost::beast::http::request_parser<boost::beast::http::string_body>> parser_;
  std::shared_ptr<void> pending_;  // the response being written
};

/// Builds the Router's Request from a Beast request, with the caller's identity. Throws ApiError
/// for a malformed target.
Request to_request(const boost::beast::http::request<boost::beast::http::string_body>& req,
                   const Authenticator& auth);

}  // namespace jointrig::web
