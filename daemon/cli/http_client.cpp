#include "daemon/cli/http_client.hpp"

#include <openssl/ssl.h>

#include <boost/asio/connect.hpp>
#include <boost/asio/io_context.hpp>
#include <boost/asio/ip/address.hpp>
#include <boost/asio/ip/tcp.hpp>
#include <boost/asio/ssl.hpp>
#include <boost/beast/core.hpp>
#include <boost/beast/http.hpp>
#include <boost/beast/ssl.hpp>
#include <boost/url/parse.hpp>
#include <fstream>
#include <limits>
#include <optional>

#include "rt_core/core/field_error.hpp"

namespace jointrig::client {

namespace beast = boost::beast;
namespace http = beast::http;
namespace net = boost::asio;
namespace ssl = net::ssl;
using tcp = net::ip::tcp;

namespace {

// A reply's body in memory at most (an error or a JSON document; samples go to files).
constexpr std::uint64_t kMaxBodyBytes = 256ULL << 20;

// Runs the io_context until the operation that `start` begins has completed; returns its error.
// The operation's stream carries its own expiry (beast::tcp_stream::expires_after), so this
// returns after the timeout at the latest.
template <class Start>
beast::error_code await(net::io_context& ioc, Start&& start) {
  beast::error_code result;
  start([&result](beast::error_code ec, auto&&...) { result = ec; });
  ioc.restart();
  ioc.run();
  return result;
}

std::string describe(const beast::error_code& ec) {
  if (ec == beast::error::timeout) return "timed out";
  return ec.message();
}

// One request and its reply over a connected (and, for TLS, handshaken) stream.
template <class Stream>
HttpReply transfer(net::io_context& ioc, Stream& stream,
                   const http::request<http::string_body>& req, const std::filesystem::path* file,
                   std::chrono::milliseconds timeout, const std::string& url) {
  auto& lowest = beast::get_lowest_layer(stream);
  const auto broken = [&](const std::string& what, const beast::error_code& ec) {
    return Unreachable("the daemon at " + url + " did not answer: " + what + " " + describe(ec));
  };
  lowest.expires_after(timeout);
  if (const auto ec = await(ioc, [&](auto h) { http::async_write(stream, req, h); })) {
    throw broken("sending the request", ec);
  }
  beast::flat_buffer buffer;
  http::response_parser<http::empty_body> head;
  head.body_limit(std::numeric_limits<std::uint64_t>::max());
  lowest.expires_after(timeout);
  if (const auto ec =
          await(ioc, [&](auto h) { http::async_read_header(stream, buffer, head, h); })) {
    throw broken("reading the answer", ec);
  }
  HttpReply reply;
  reply.status = head.get().result_int();
  for (const auto& f : head.get()) {
    reply.headers[std::string(f.name_string())] = std::string(f.value());
  }
  reply.content_type = std::string(head.get()[http::field::content_type]);

  // The body, read chunk by chunk so that the timeout restarts with each one.
  const auto read_body = [&](auto& parser) {
    while (!parser.is_done()) {
      lowest.expires_after(timeout);
      if (const auto ec =
              await(ioc, [&](auto h) { http::async_read_some(stream, buffer, parser, h); })) {
        throw broken("reading the answer's body", ec);
      }
    }
  };
  if (file != nullptr && reply.status == 200) {
    http::response_parser<http::file_body> parser(std::move(head));
    beast::error_code ec;
    parser.get().body().open(file->c_str(), beast::file_mode::write, ec);
    if (ec) throw std::runtime_error(file->string() + ": cannot write: " + ec.message());
    try {
      read_body(parser);
    } catch (...) {
      parser.get().body().close();
      std::error_code ignored;
      std::filesystem::remove(*file, ignored);
      throw;
    }
  } else {
    http::response_parser<http::string_body> parser(std::move(head));
    parser.body_limit(kMaxBodyBytes);
    read_body(parser);
    reply.body = std::move(parser.get().body());
  }
  return reply;
}

}  // namespace

Endpoint parse_endpoint(const std::string& url, const std::string& field) {
  const auto parsed = boost::urls::parse_absolute_uri(url);
  if (!parsed) {
    throw FieldError(
        field, field + ": '" + url + "' is not an absolute URL (e.g. " + "http://127.0.0.1:8080)");
  }
  const auto& u = *parsed;
  Endpoint e;
  e.url = url;
  const std::string scheme(u.scheme());
  if (scheme != "http" && scheme != "https") {
    throw FieldError(field, field + ": the scheme must be http or https, got '" + scheme + "'");
  }
  e.tls = scheme == "https";
  if (!u.has_authority() || u.encoded_host().empty()) {
    throw FieldError(field, field + ": '" + url + "' names no host");
  }
  if (u.has_userinfo()) {
    throw FieldError(field, field + ": user info in the URL is not supported; use --token");
  }
  if (u.has_query() || u.has_fragment()) {
    throw FieldError(field, field + ": the URL must not have a query or a fragment");
  }
  e.host = u.host_address();
  if (u.has_port()) {
    const std::string port(u.port());
    if (port.empty() || port.size() > 5 || std::stoul(port) == 0 || std::stoul(port) > 65535) {
      throw FieldError(field, field + ": port '" + std::string(u.port()) + "' is not in 1..65535");
    }
    e.port = std::string(u.port());
  } else {
    e.port = e.tls ? "443" : "80";
  }
  e.host_header = std::string(u.encoded_host_and_port());
  e.base_path = std::string(u.encoded_path());
  while (!e.base_path.empty() && e.base_path.back() == '/') e.base_path.pop_back();
  return e;
}

HttpClient::HttpClient(ClientOptions options)
    : options_(std::move(options)), endpoint_(parse_endpoint(options_.url)) {
  if (!options_.ca_file.empty() && !std::ifstream(options_.ca_file)) {
    throw FieldError("--ca", "--ca: " + options_.ca_file + ": cannot read the file");
  }
}

HttpReply HttpClient::get(const std::string& target) {
  return exchange("GET", target, {}, nullptr);
}

HttpReply HttpClient::post(const std::string& target, const std::string& json_body) {
  return exchange("POST", target, json_body, nullptr);
}

HttpReply HttpClient::download(const std::string& target, const std::filesystem::path& file) {
  return exchange("GET", target, {}, &file);
}

HttpReply HttpClient::exchange(const std::string& method, const std::string& target,
                               const std::string& body, const std::filesystem::path* file) {
  const Endpoint& e = endpoint_;
  http::request<http::string_body> req(http::string_to_verb(method), e.base_path + target, 11);
  req.set(http::field::host, e.host_header);
  req.set(http::field::user_agent, "jointrig-cli");
  req.set(http::field::accept, "application/json, */*");
  if (!options_.token.empty()) req.set(http::field::authorization, "Bearer " + options_.token);
  if (!body.empty()) {
    req.set(http::field::content_type, "application/json");
    req.body() = body;
  }
  req.keep_alive(false);
  req.prepare_payload();

  net::io_context ioc;
  tcp::resolver resolver(ioc);
  beast::error_code ec;
  const auto addresses = resolver.resolve(e.host, e.port, ec);
  if (ec) {
    throw Unreachable("cannot reach the daemon at " + e.url + ": " + e.host +
                      " does not resolve (" + ec.message() + ")");
  }
  const auto connect = [&](beast::tcp_stream& tcp) {
    tcp.expires_after(options_.timeout);
    if (const auto err = await(ioc, [&](auto h) { tcp.async_connect(addresses, h); })) {
      throw Unreachable("cannot reach the daemon at " + e.url + ": connecting to " + e.host_header +
                        " " + describe(err) + " (is jointrigd running there?)");
    }
  };
  if (!e.tls) {
    beast::tcp_stream stream(ioc);
    connect(stream);
    HttpReply reply = transfer(ioc, stream, req, file, options_.timeout, e.url);
    stream.socket().shutdown(tcp::socket::shutdown_both, ec);
    return reply;
  }

  ssl::context ctx(ssl::context::tls_client);
  ctx.set_options(ssl::context::default_workarounds | ssl::context::no_sslv2 |
                  ssl::context::no_sslv3 | ssl::context::no_tlsv1 | ssl::context::no_tlsv1_1);
  if (options_.insecure) {
    ctx.set_verify_mode(ssl::verify_none);
  } else {
    ctx.set_verify_mode(ssl::verify_peer);
    if (options_.ca_file.empty()) {
      ctx.set_default_verify_paths(ec);
    } else {
      ctx.load_verify_file(options_.ca_file, ec);
      if (ec) {
        throw FieldError("--ca", "--ca: " + options_.ca_file + ": not a PEM certificate file (" +
                                     describe(ec) + ")");
      }
    }
  }
  beast::ssl_stream<beast::tcp_stream> stream(ioc, ctx);
  if (!options_.insecure) stream.set_verify_callback(ssl::host_name_verification(e.host));
  // SNI, for a name only (RFC 6066 forbids IP literals there).
  net::ip::make_address(e.host, ec);
  if (ec && SSL_set_tlsext_host_name(stream.native_handle(), e.host.c_str()) != 1) {
    throw Unreachable("cannot reach the daemon at " + e.url + ": setting the TLS server name " +
                      "failed");
  }
  connect(beast::get_lowest_layer(stream));
  beast::get_lowest_layer(stream).expires_after(options_.timeout);
  if (const auto err =
          await(ioc, [&](auto h) { stream.async_handshake(ssl::stream_base::client, h); })) {
    const long verify = SSL_get_verify_result(stream.native_handle());
    std::string why = describe(err);
    if (verify != X509_V_OK) {
      why += ": " + std::string(X509_verify_cert_error_string(verify)) +
             " (give the daemon's CA with --ca FILE, or --insecure to skip the check)";
    } else if (why.find("certificate verify failed") != std::string::npos) {
      why += ": the certificate does not name " + e.host +
             " (give the daemon's CA with --ca FILE, or --insecure to skip the check)";
    }
    throw Unreachable("cannot reach the daemon at " + e.url + ": TLS handshake failed: " + why);
  }
  HttpReply reply = transfer(ioc, stream, req, file, options_.timeout, e.url);
  // The server closes after the answer (Connection: close); a TLS close_notify is a courtesy
  // that a closed peer may not answer, so the shutdown is bounded and its error ignored.
  beast::get_lowest_layer(stream).expires_after(std::chrono::seconds(1));
  (void)await(ioc, [&](auto h) { stream.async_shutdown(h); });
  return reply;
}

}  // namespace jointrig::client
