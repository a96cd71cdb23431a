#include "web/http_session.hpp"

#include <boost/asio/dispatch.hpp>
#include <boost/beast/websocket.hpp>

#include "web/api_error.hpp"
#include "web/static_files.hpp"
#include "web/websocket_session.hpp"

namespace jointrig::web {

namespace beast = boost::beast;
namespace http = beast::http;

namespace {

struct Identified {
  Role role = Role::none;
  std::string name;
  bool bad_token = false;
};

Identified identify(const std::string& token, const Authenticator& auth) {
  if (!auth.tokens_configured()) return {Role::admin, "local", false};
  if (token.empty()) return {};
  if (auto id = auth.verify(token)) return {id->role, id->name, false};
  return {Role::none, "", true};
}

std::string bearer(const http::request<http::string_body>& req) {
  const auto it = req.find(http::field::authorization);
  if (it == req.end()) return {};
  const std::string v(it->value());
  const std::string prefix = "Bearer ";
  return v.rfind(prefix, 0) == 0 ? v.substr(prefix.size()) : std::string();
}

}  // namespace

Request to_request(const http::request<http::string_body>& req, const Authenticator& auth) {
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
  std::string token = bearer(req);
  if (token.empty() && r.query.count("token") != 0) token = r.query.at("token");
  const Identified id = identify(token, auth);
  if (id.bad_token) throw ApiError(401, "unauthorized", "unknown or revoked token");
  r.role = id.role;
  r.caller = id.name;
  return r;
}

HttpSession::HttpSession(boost::asio::ip::tcp::socket&& socket, const ServerContext& ctx)
    : stream_(std::move(socket)), ctx_(ctx) {}

void HttpSession::run() {
  boost::asio::dispatch(stream_.get_executor(),
                        beast::bind_front_handler(&HttpSession::do_read, shared_from_this()));
}

void HttpSession::do_read() {
  parser_.emplace();
  parser_->body_limit(ctx_.options.body_limit_bytes);
  stream_.expires_after(ctx_.options.read_timeout);
  http::async_read(stream_, buffer_, *parser_,
                   beast::bind_front_handler(&HttpSession::on_read, shared_from_this()));
}

void HttpSession::on_read(beast::error_code ec, std::size_t /*bytes*/) {
  if (ec == http::error::end_of_stream) return do_close();
  if (ec == http::error::body_limit) {
    const Response e = error_response(
        413, "payload_too_large",
        "request body exceeds " + std::to_string(ctx_.options.body_limit_bytes) + " bytes");
    http::response<http::string_body> res{http::status::payload_too_large, 11};
    res.set(http::field::content_type, e.content_type);
    res.keep_alive(false);
    res.body() = e.body;
    res.prepare_payload();
    return send(std::move(res));
  }
  if (ec) return;  // timeout or reset: drop the connection

  auto req = parser_->release();
  Response out;
  try {
    Request r = to_request(req, ctx_.auth);
    if (beast::websocket::is_upgrade(req)) {
      if (r.path != "/api/v1/stream") {
        out = error_response(404, "not_found", "no WebSocket at " + r.path);
      } else if (r.role < Role::viewer) {
        out = error_response(401, "unauthorized", "a token is required for the stream");
      } else {
        beast::get_lowest_layer(stream_).expires_never();
        std::make_shared<WebsocketSession>(std::move(stream_), ctx_.broadcaster)
            ->run(std::move(req));
        return;
      }
    } else if (r.path.rfind("/api/", 0) == 0) {
      out = ctx_.router.dispatch(std::move(r));
    } else if (r.method != http::verb::get && r.method != http::verb::head) {
      out = error_response(405, "method_not_allowed", "static files are read-only");
    } else if (auto f = find_static(r.path)) {
      out = {200, f->content_type, std::move(f->body), {}};
    } else {
      out = error_response(404, "not_found", "no such file: " + r.path);
    }
  } catch (const ApiError& e) {
    out = error_response(e.status, e.code, e.what(), e.field);
  }

  http::response<http::string_body> res{static_cast<http::status>(out.status), req.version()};
  res.set(http::field::server, "jointrigd");
  res.set(http::field::content_type, out.content_type);
  if (req.target().starts_with("/api/")) res.set(http::field::cache_control, "no-store");
  for (const auto& [k, v] : out.headers) res.set(k, v);
  res.keep_alive(req.keep_alive());
  res.body() = std::move(out.body);
  res.prepare_payload();
  if (req.method() == http::verb::head) res.body().clear();
  send(std::move(res));
}

std::optional<StaticFile> HttpSession::find_static(const std::string& path) const {
  for (const auto& [prefix, dir] : ctx_.options.static_mounts) {
    if (path.rfind(prefix, 0) == 0) {
      std::string rest(1, '/');
      rest.append(path, prefix.size());
      return load_static(dir, rest);
    }
  }
  return load_static(ctx_.options.static_dir, path);
}

void HttpSession::send(http::response<http::string_body> res) {
  auto sp = std::make_shared<http::response<http::string_body>>(std::move(res));
  pending_ = sp;
  http::async_write(
      stream_, *sp,
      beast::bind_front_handler(&HttpSession::on_write, shared_from_this(), sp->need_eof()));
}

void HttpSession::on_write(bool close, beast::error_code ec, std::size_t /*bytes*/) {
  if (ec) return;
  pending_.reset();
  if (close) return do_close();
  do_read();
}

void HttpSession::do_close() {
  beast::error_code ec;
  stream_.socket().shutdown(boost::asio::ip::tcp::socket::shutdown_send, ec);
}

}  // namespace jointrig::web
