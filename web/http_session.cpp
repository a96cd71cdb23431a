#include "web/http_session.hpp"

#include <spdlog/spdlog.h>

#include <array>
#include <boost/asio/dispatch.hpp>
#include <boost/asio/post.hpp>
#include <boost/asio/write.hpp>
#include <boost/beast/websocket.hpp>
#include <charconv>

#include "web/api_error.hpp"
#include "web/request_guard.hpp"
#include "web/static_files.hpp"
#include "web/websocket_session.hpp"

namespace jointrig::web {

namespace beast = boost::beast;
namespace http = beast::http;

namespace {

std::string bearer(const http::request<http::string_body>& req) {
  const auto it = req.find(http::field::authorization);
  if (it == req.end()) return {};
  const std::string v(it->value());
  const std::string prefix = "Bearer ";
  return v.rfind(prefix, 0) == 0 ? v.substr(prefix.size()) : std::string();
}

bool mutating(http::verb v) {
  return v != http::verb::get && v != http::verb::head && v != http::verb::options;
}

Response internal_error(const std::string& what) {
  return error_response(500, "internal", "internal error: " + what);
}

}  // namespace

Request to_request(const http::request<http::string_body>& req) {
  Request r;
  r.method = req.method();
  r.target = std::string(req.target());
  const auto q = r.target.find('?');
  const auto path = percent_decode(r.target.substr(0, q), false);
  if (!path) throw ApiError::bad_request("malformed request path");
  r.path = *path;
  if (q != std::string::npos) r.query = parse_query(r.target.substr(q + 1));
  r.body = req.body();
  if (const auto it = req.find(http::field::content_type); it != req.end()) {
    r.content_type = std::string(it->value());
  }
  if (const auto it = req.find(http::field::accept); it != req.end()) {
    r.accept = std::string(it->value());
  }
  return r;
}

template <class Stream>
HttpSession<Stream>::HttpSession(Stream&& stream, const ServerContext& ctx,
                                 ConnectionLimiter::Slot slot)
    : stream_(std::move(stream)), ctx_(ctx), slot_(std::move(slot)) {
  beast::error_code ec;
  const auto endpoint = beast::get_lowest_layer(stream_).socket().remote_endpoint(ec);
  if (!ec) peer_ = endpoint.address();
}

template <class Stream>
template <class Then>
void HttpSession<Stream>::start(Then then) {
  if constexpr (kTls) {
    beast::get_lowest_layer(stream_).expires_after(ctx_.options.read_timeout);
    stream_.async_handshake(
        boost::asio::ssl::stream_base::server,
        [self = this->shared_from_this(), then = std::move(then)](beast::error_code ec) mutable {
          // Not TLS (a plain HTTP request, a scanner), a bad handshake or a timeout: nothing
          // can be answered on this connection; it is closed.
          if (ec) return;
          then(*self);
        });
  } else {
    boost::asio::dispatch(
        stream_.get_executor(),
        [self = this->shared_from_this(), then = std::move(then)]() mutable { then(*self); });
  }
}

template <class Stream>
void HttpSession<Stream>::run() {
  start([](HttpSession& s) { s.do_read(); });
}

template <class Stream>
void HttpSession<Stream>::refuse(Response why) {
  start(
      [why = std::move(why)](HttpSession& s) mutable { s.send(std::move(why), 11, false, false); });
}

template <class Stream>
void HttpSession<Stream>::do_read() {
  parser_.emplace();
  parser_->body_limit(ctx_.options.body_limit_bytes);
  beast::get_lowest_layer(stream_).expires_after(ctx_.options.read_timeout);
  http::async_read_header(
      stream_, buffer_, *parser_,
      beast::bind_front_handler(&HttpSession::on_header, this->shared_from_this()));
}

template <class Stream>
bool HttpSession<Stream>::answer_read_error(beast::error_code ec) {
  if (ec.category() != http::make_error_code(http::error::bad_target).category() ||
      ec == http::error::partial_message) {
    return false;  // timeout, reset, or the client went away mid-message
  }
  if (ec == http::error::body_limit) {
    reject(error_response(
        413, "payload_too_large",
        "request body exceeds " + std::to_string(ctx_.options.body_limit_bytes) + " bytes"));
  } else if (ec == http::error::header_limit) {
    reject(error_response(431, "header_too_large", "the request header is too large"));
  } else {
    reject(error_response(400, "bad_request", "malformed HTTP request: " + ec.message()));
  }
  return true;
}

template <class Stream>
void HttpSession<Stream>::on_header(beast::error_code ec, std::size_t /*bytes*/) {
  if (ec == http::error::end_of_stream) return do_close();
  if (ec) {
    answer_read_error(ec);
    return;
  }
  try {
    if (auto refusal = screen()) return reject(std::move(*refusal));
  } catch (const ApiError& e) {
    return reject(error_response(e.status, e.code, e.what(), e.field));
  } catch (const std::exception& e) {
    spdlog::error("http: {} {}: {}", http::to_string(parser_->get().method()), request_.path,
                  e.what());
    return reject(internal_error(e.what()));
  } catch (...) {
    return reject(internal_error("unknown exception"));
  }
  if (parser_->is_done()) return handle();
  const auto expect = parser_->get().find(http::field::expect);
  if (expect != parser_->get().end() && beast::iequals(expect->value(), "100-continue")) {
    // The client waits for a go-ahead before it sends the body: the header has passed.
    auto go = std::make_shared<http::response<http::empty_body>>(http::status::continue_,
                                                                 parser_->get().version());
    pending_ = go;
    http::async_write(stream_, *go,
                      [self = this->shared_from_this()](beast::error_code write_ec, std::size_t) {
                        if (write_ec) return;
                        self->pending_.reset();
                        self->read_body();
                      });
    return;
  }
  read_body();
}

template <class Stream>
void HttpSession<Stream>::read_body() {
  http::async_read(stream_, buffer_, *parser_,
                   beast::bind_front_handler(&HttpSession::on_read, this->shared_from_this()));
}

template <class Stream>
void HttpSession<Stream>::on_read(beast::error_code ec, std::size_t /*bytes*/) {
  if (ec) {
    answer_read_error(ec);
    return;
  }
  handle();
}

template <class Stream>
std::optional<Response> HttpSession<Stream>::screen() {
  const auto& req = parser_->get();
  const auto host = req.find(http::field::host);
  if (host == req.end()) {
    return error_response(400, "bad_request", "the Host header is required");
  }
  if (!host_allowed(host->value(), ctx_.bound, ctx_.options.host_names)) {
    return error_response(421, "misdirected_request",
                          "Host '" + std::string(host->value()) +
                              "' is not a name of this server (see http.host_names)",
                          "Host");
  }
  const bool upgrade = beast::websocket::is_upgrade(req);
  if (mutating(req.method()) || upgrade) {
    if (const auto origin = req.find(http::field::origin); origin != req.end()) {
      if (!origin_allowed(origin->value(), host->value(), ctx_.options.allowed_origins, kTls)) {
        return error_response(403, "forbidden_origin",
                              "Origin '" + std::string(origin->value()) +
                                  "' may not send this request (see http.allowed_origins)",
                              "Origin");
      }
    }
  }
  const bool has_body = parser_->chunked() || parser_->content_length().value_or(0) > 0;
  if (has_body) {
    const auto type = req.find(http::field::content_type);
    if (type == req.end() || !is_json_media_type(type->value())) {
      return error_response(
          415, "unsupported_media_type",
          "a request body must be Content-Type: application/json (got " +
              (type == req.end() ? std::string("none") : "'" + std::string(type->value()) + "'") +
              ")",
          "Content-Type");
    }
  }
  request_ = to_request(req);
  api_ = request_.path.starts_with("/api/");
  return authenticate(has_body);
}

template <class Stream>
std::optional<Response> HttpSession<Stream>::authenticate(bool has_body) {
  request_.role = Role::none;
  request_.caller.clear();
  if (ctx_.auth.mode() == AuthMode::none) {
    request_.role = Role::admin;
    request_.caller = "local";
    return std::nullopt;
  }
  const auto& req = parser_->get();
  const bool upgrade = beast::websocket::is_upgrade(req);
  std::string token = bearer(req);
  // Browsers cannot set headers on a WebSocket: there, and only there, ?token= is accepted.
  if (token.empty() && upgrade && request_.query.count("token") != 0) {
    token = request_.query.at("token");
  }
  if (token.empty()) {
    if (!has_body) return std::nullopt;  // the route decides: public, or 401
    Response res = error_response(401, "unauthorized", "a bearer token is required");
    res.headers.emplace_back("WWW-Authenticate", "Bearer");
    return res;
  }
  const auto now = AuthThrottle::Clock::now();
  if (const auto wait = ctx_.auth_throttle.blocked(peer_, now)) {
    Response res = error_response(429, "too_many_requests",
                                  "too many failed authentications from this address; retry in " +
                                      std::to_string(wait->count()) + " s");
    res.headers.emplace_back("Retry-After", std::to_string(wait->count()));
    return res;
  }
  if (const auto id = ctx_.auth.verify(token)) {
    ctx_.auth_throttle.succeeded(peer_);
    request_.role = id->role;
    request_.caller = id->name;
    return std::nullopt;
  }
  const auto block = ctx_.auth_throttle.failed(peer_, now);
  spdlog::warn("http: failed authentication from {}: unknown or revoked token ({} {})",
               peer_.to_string(), http::to_string(req.method()), request_.path);
  if (block) {
    spdlog::warn("http: {} blocked from authenticating for {} s after {} failures",
                 peer_.to_string(), block->count(), ctx_.options.auth_failures_allowed);
  }
  Response res = error_response(401, "unauthorized", "unknown or revoked token");
  res.headers.emplace_back("WWW-Authenticate", "Bearer error=\"invalid_token\"");
  return res;
}

template <class Stream>
void HttpSession<Stream>::handle() {
  auto& req = parser_->get();
  request_.body = std::move(req.body());
  const unsigned version = req.version();
  const bool keep_alive = req.keep_alive();
  const bool head = req.method() == http::verb::head;
  Response out;
  try {
    Request& r = request_;
    if (beast::websocket::is_upgrade(req)) {
      if (r.path != "/api/v1/stream") {
        out = error_response(404, "not_found", "no WebSocket at " + r.path);
      } else if (r.role < Role::viewer) {
        out = error_response(401, "unauthorized", "a token is required for the stream");
      } else {
        beast::get_lowest_layer(stream_).expires_never();
        std::make_shared<WebsocketSessionOver<Stream>>(std::move(stream_), ctx_.broadcaster,
                                                       ctx_.options.websocket_message_limit_bytes,
                                                       std::move(slot_))
            ->run(parser_->release());
        return;
      }
    } else if (r.path.rfind("/api/", 0) == 0) {
      return dispatch(version, keep_alive, head);
    } else if (r.method != http::verb::get && r.method != http::verb::head) {
      out = error_response(405, "method_not_allowed", "static files are read-only");
    } else if (auto f = find_static(r.path)) {
      out = {200, f->content_type, std::move(f->body), {}};
    } else {
      out = error_response(404, "not_found", "no such file: " + r.path);
    }
  } catch (const ApiError& e) {
    out = error_response(e.status, e.code, e.what(), e.field);
  } catch (const std::exception& e) {
    spdlog::error("http: {} {}: {}", http::to_string(req.method()), request_.path, e.what());
    out = internal_error(e.what());
  } catch (...) {
    out = internal_error("unknown exception");
  }
  send(std::move(out), version, keep_alive, head);
}

template <class Stream>
void HttpSession<Stream>::dispatch(unsigned version, bool keep_alive, bool head) {
  // No timer runs while the handler does (the read is over, the write not begun).
  beast::get_lowest_layer(stream_).expires_never();
  path_ = request_.path;  // request_ goes to the handler
  const Lane lane = ctx_.router.lane_of(request_.method, request_.path);
  boost::asio::any_io_executor where = ctx_.work;
  if (lane == Lane::estop) where = ctx_.estop;
  if (lane == Lane::urgent) where = ctx_.urgent;
  if (lane == Lane::analysis) {
    if (ctx_.analysis_in_flight->fetch_add(1) >= ctx_.options.analysis_concurrency) {
      ctx_.analysis_in_flight->fetch_sub(1);
      const auto retry = std::to_string(ctx_.options.analysis_retry_after.count());
      Response busy = error_response(
          503, "unavailable",
          "every analysis slot is taken (" + std::to_string(ctx_.options.analysis_concurrency) +
              " at once, http.analysis_concurrency); retry in " + retry + " s");
      busy.headers.emplace_back("Retry-After", retry);
      return send(std::move(busy), version, keep_alive, head);
    }
    where = ctx_.analysis;
  }
  boost::asio::post(where, [self = this->shared_from_this(), lane, version, keep_alive, head] {
    // Router::dispatch never throws; what it returns goes back to the connection's strand.
    Response out;
    try {
      out = self->ctx_.router.dispatch(std::move(self->request_));
    } catch (const std::exception& e) {  // std::bad_alloc, say
      out = internal_error(e.what());
    }
    if (lane == Lane::analysis) self->ctx_.analysis_in_flight->fetch_sub(1);
    boost::asio::post(self->stream_.get_executor(),
                      [self, out = std::move(out), version, keep_alive, head]() mutable {
                        self->send(std::move(out), version, keep_alive, head);
                      });
  });
}

template <class Stream>
void HttpSession<Stream>::reject(Response out) {
  const auto& req = parser_->get();
  send(std::move(out), req.version() == 10 ? 10 : 11, false, req.method() == http::verb::head);
}

template <class Stream>
std::optional<StaticFile> HttpSession<Stream>::find_static(const std::string& path) const {
  for (const auto& [prefix, dir] : ctx_.options.static_mounts) {
    if (path.rfind(prefix, 0) == 0) {
      std::string rest(1, '/');
      rest.append(path, prefix.size());
      return load_static(dir, rest);
    }
  }
  return load_static(ctx_.options.static_dir, path);
}

template <class Stream>
void HttpSession<Stream>::send(Response out, unsigned version, bool keep_alive, bool head) {
  if (out.stream) return send_stream(std::move(out), version, keep_alive, head);
  auto res = std::make_shared<http::response<http::string_body>>(
      static_cast<http::status>(out.status), version);
  res->set(http::field::server, "jointrigd");
  res->set(http::field::content_type, out.content_type);
  if (out.status >= 400 || api_) {
    res->set(http::field::cache_control, "no-store");
  }
  for (const auto& [k, v] : security_headers()) res->set(k, v);
  for (const auto& [k, v] : out.headers) res->set(k, v);
  res->keep_alive(keep_alive);
  res->body() = std::move(out.body);
  res->prepare_payload();
  if (head) res->body().clear();
  pending_ = res;
  beast::get_lowest_layer(stream_).expires_after(ctx_.options.write_timeout);
  http::async_write(
      stream_, *res,
      beast::bind_front_handler(&HttpSession::on_write, this->shared_from_this(), res->need_eof()));
}

template <class Stream>
void HttpSession<Stream>::on_write(bool close, beast::error_code ec, std::size_t /*bytes*/) {
  if (ec) {
    if (ec == beast::error::timeout) {
      spdlog::warn("http: dropped {}: the answer to {} made no progress in {} s", peer_.to_string(),
                   path_, ctx_.options.write_timeout.count());
    }
    return;
  }
  finish_response(close);
}

template <class Stream>
void HttpSession<Stream>::finish_response(bool close) {
  pending_.reset();
  if (close) return do_close();
  request_ = {};
  api_ = false;
  do_read();
}

namespace {
constexpr std::size_t kWriteSlice = std::size_t{64} * 1024;
}  // namespace

template <class Stream>
void HttpSession<Stream>::send_stream(Response out, unsigned version, bool keep_alive, bool head) {
  auto res = std::make_shared<http::response<http::empty_body>>(
      static_cast<http::status>(out.status), version);
  res->set(http::field::server, "jointrigd");
  res->set(http::field::content_type, out.content_type);
  res->set(http::field::cache_control, "no-store");
  for (const auto& [k, v] : security_headers()) res->set(k, v);
  for (const auto& [k, v] : out.headers) res->set(k, v);
  res->keep_alive(keep_alive);
  res->chunked(true);
  auto serializer = std::make_shared<http::response_serializer<http::empty_body>>(*res);
  pending_ = serializer;
  const bool close = !keep_alive;
  beast::get_lowest_layer(stream_).expires_after(ctx_.options.write_timeout);
  http::async_write_header(
      stream_, *serializer,
      [self = this->shared_from_this(), res, serializer, body = std::move(out.stream), close, head](
          beast::error_code ec, std::size_t) mutable {
        if (ec) return self->on_write(close, ec, 0);
        if (head) return self->finish_response(close);
        self->next_chunk(std::move(body), close);
      });
}

template <class Stream>
void HttpSession<Stream>::next_chunk(std::shared_ptr<BodyStream> body, bool close) {
  boost::asio::post(ctx_.work, [self = this->shared_from_this(), body = std::move(body),
                                close]() mutable {
    auto part = std::make_shared<std::string>();
    bool more = false;
    std::string failure;
    try {
      more = body->next(*part);
    } catch (const std::exception& e) {
      failure = e.what();
    } catch (...) {
      failure = "unknown exception";
    }
    boost::asio::post(self->stream_.get_executor(), [self, body = std::move(body), part, more,
                                                     close,
                                                     failure = std::move(failure)]() mutable {
      if (!failure.empty()) {
        // The status is sent: cut the connection, so the client sees an incomplete body.
        spdlog::error("http: {} to {} cut off: {}", self->path_, self->peer_.to_string(), failure);
        beast::error_code ec;
        beast::get_lowest_layer(self->stream_).socket().close(ec);
        return;
      }
      // The chunk's framing (RFC 9112 7.1) around the part; the last chunk after the last part.
      auto framed = std::make_shared<std::string>();
      if (!part->empty()) {
        std::array<char, 20> size{};
        const auto [end, ec] =
            std::to_chars(size.data(), size.data() + size.size(), part->size(), 16);
        (void)ec;
        framed->reserve(part->size() + 32);
        framed->append(size.data(), end);
        framed->append("\r\n");
        framed->append(*part);
        framed->append("\r\n");
      }
      if (!more) framed->append("0\r\n\r\n");
      self->write_slices(std::move(framed), 0, more, std::move(body), close);
    });
  });
}

template <class Stream>
void HttpSession<Stream>::write_slices(std::shared_ptr<std::string> data, std::size_t offset,
                                       bool more, std::shared_ptr<BodyStream> body, bool close) {
  if (offset >= data->size()) {
    if (more) return next_chunk(std::move(body), close);
    return finish_response(close);
  }
  const std::size_t n = std::min(kWriteSlice, data->size() - offset);
  beast::get_lowest_layer(stream_).expires_after(ctx_.options.write_timeout);
  boost::asio::async_write(
      stream_, boost::asio::buffer(data->data() + offset, n),
      [self = this->shared_from_this(), data, offset, more, body = std::move(body), close](
          beast::error_code ec, std::size_t written) mutable {
        if (ec) return self->on_write(close, ec, 0);
        self->write_slices(std::move(data), offset + written, more, std::move(body), close);
      });
}

template <class Stream>
void HttpSession<Stream>::do_close() {
  if constexpr (kTls) {
    // close_notify, under the write timeout; the socket closes when the session ends.
    beast::get_lowest_layer(stream_).expires_after(ctx_.options.write_timeout);
    stream_.async_shutdown([self = this->shared_from_this()](beast::error_code) {});
  } else {
    beast::error_code ec;
    stream_.socket().shutdown(boost::asio::ip::tcp::socket::shutdown_send, ec);
  }
}

template class HttpSession<PlainStream>;
template class HttpSession<TlsStream>;

}  // namespace jointrig::web
