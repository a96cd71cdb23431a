#pragma once
// One HTTP connection: reads each request's header first and screens it (Host, Origin,
// Content-Type, the bearer token with the per-address back-off) before it reads the body with a
// body limit and a read timeout; answers from the Router or the static folder, and hands
// /api/v1/stream upgrades to a WebsocketSession. Follows Beast's advanced_server example; over
// TLS (http.tls_cert, http.tls_key) after the handshake, as in advanced_server_flex.

#include <boost/asio/ip/address.hpp>
#include <boost/beast/core.hpp>
#include <boost/beast/http.hpp>
#include <boost/beast/ssl.hpp>
#include <memory>
#include <optional>
#include <type_traits>

#include "web/server_context.hpp"
#include "web/static_files.hpp"

namespace jointrig::web {

using PlainStream = boost::beast::tcp_stream;
using TlsStream = boost::beast::ssl_stream<boost::beast::tcp_stream>;

/// Stream: PlainStream or TlsStream (whose handshake run() and refuse() do first, under the read
/// timeout; a client that does not speak TLS, e.g. a plain HTTP request, is dropped there).
template <class Stream>
class HttpSession : public std::enable_shared_from_this<HttpSession<Stream>> {
 public:
  /// `slot` is the connection's place under the caps (held as long as the connection lives).
  HttpSession(Stream&& stream, const ServerContext& ctx, ConnectionLimiter::Slot slot);
  void run();
  /// Answers `why` (e.g. 503 when the connection caps are reached) and closes.
  void refuse(Response why);

 private:
  static constexpr bool kTls = std::is_same_v<Stream, TlsStream>;
  /// The TLS handshake (nothing for PlainStream), then `then` on the strand.
  template <class Then>
  void start(Then then);
  void do_read();
  void on_header(boost::beast::error_code ec, std::size_t bytes);
  /// Reads the body of a screened request (after "100 Continue" when the client asked).
  void read_body();
  void on_read(boost::beast::error_code ec, std::size_t bytes);
  /// The checks on the header; an answer if the request is refused.
  std::optional<Response> screen();
  /// The caller's identity from the header, or the refusal (401, 429).
  std::optional<Response> authenticate(bool has_body);
  void handle();
  /// Runs the API request's route on its lane's executor and sends the answer from the strand.
  void dispatch(unsigned version, bool keep_alive, bool head);
  /// Answers a request whose body may be unread, and closes.
  void reject(Response out);
  /// Answers a read error that is the client's fault (400, 413, 431); false for a dropped
  /// connection (timeout, reset).
  bool answer_read_error(boost::beast::error_code ec);
  void send(Response out, unsigned version, bool keep_alive, bool head);
  void on_write(bool close, boost::beast::error_code ec, std::size_t bytes);
  /// Sends a streamed body (Response::stream) with chunked transfer encoding.
  void send_stream(Response out, unsigned version, bool keep_alive, bool head);
  /// Produces the next chunk on a work thread and writes it from the strand.
  void next_chunk(std::shared_ptr<BodyStream> body, bool close);
  /// Writes `data` from `offset` in slices, each under the write timeout; then the next chunk
  /// (`more`) or the end of the response.
  void write_slices(std::shared_ptr<std::string> data, std::size_t offset, bool more,
                    std::shared_ptr<BodyStream> body, bool close);
  void finish_response(bool close);
  void do_close();
  [[nodiscard]] std::optional<StaticFile> find_static(const std::string& path) const;

  Stream stream_;
  boost::beast::flat_buffer buffer_;
  const ServerContext& ctx_;
  ConnectionLimiter::Slot slot_;
  boost::asio::ip::address peer_;
  std::optional<boost::beast::http::request_parser<boost::beast::http::string_body>> parser_;
  Request request_;                // built from the header; the body is added once read
  bool api_ = false;               // request_ is under /api/
  std::string path_;               // of the request being answered (for log lines)
  std::shared_ptr<void> pending_;  // the response being written
};

extern template class HttpSession<PlainStream>;
extern template class HttpSession<TlsStream>;

/// Builds the Router's Request from a Beast request, without the caller's identity (role
/// none). Throws ApiError for a malformed target.
Request to_request(const boost::beast::http::request<boost::beast::http::string_body>& req);

}  // namespace jointrig::web
