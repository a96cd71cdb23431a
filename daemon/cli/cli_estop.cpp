// `jointrig estop`: presses the daemon's e-stop, over the local control socket when one is
// given or the default one exists (no HTTP at all), else over HTTP (POST /api/v1/estop). Exit
// status 0 only when the daemon confirms that its loop has latched the trip; anything else is a
// loud message that the e-stop was NOT delivered and status 1.

#include <boost/asio/connect.hpp>
#include <boost/asio/ip/tcp.hpp>
#include <boost/beast/core.hpp>
#include <boost/beast/http.hpp>
#include <boost/json.hpp>
#include <boost/url/parse.hpp>
#include <chrono>
#include <cstdlib>
#include <filesystem>
#include <iostream>
#include <memory>
#include <optional>
#include <stdexcept>
#include <string>

#include "daemon/access/control_socket.hpp"
#include "daemon/cli/cli.hpp"

namespace jointrig::cli {

namespace {

namespace beast = boost::beast;
namespace http = beast::http;
namespace asio = boost::asio;

struct EstopArgs {
  std::string socket;
  std::string url;
  std::string token;
  std::string db = "./jointrig.db";
};

struct Delivered {
  std::string via;  // "socket PATH" or "URL"
  std::uint64_t tick = 0;
};

std::string env_or(const char* name, const std::string& fallback) {
  const char* v = std::getenv(name);
  return v != nullptr && *v != '\0' ? std::string(v) : fallback;
}

// Throws std::runtime_error with the reason the e-stop is not confirmed.
Delivered over_socket(const std::string& path) {
  const std::string answer = control_request(path, "estop");
  const std::string prefix = "ok tick=";
  if (answer.rfind(prefix, 0) != 0) {
    throw std::runtime_error("the daemon answered on " + path + ": " + answer);
  }
  std::size_t used = 0;
  const std::string digits = answer.substr(prefix.size());
  const unsigned long long tick = std::stoull(digits, &used);
  if (used != digits.size())
    throw std::runtime_error("unexpected answer on " + path + ": " + answer);
  return {"socket " + path, tick};
}

Delivered over_http(const std::string& url_text, const std::string& token) {
  const auto url = boost::urls::parse_uri(url_text);
  if (!url || url->scheme() != "http" || url->host().empty()) {
    throw BadInput("--url", "must be http://host[:port] (got '" + url_text + "')");
  }
  const std::string host = url->host();
  const std::string port = url->has_port() ? std::string(url->port()) : "80";
  std::string base = std::string(url->encoded_path());
  while (!base.empty() && base.back() == '/') base.pop_back();

  asio::io_context ioc;
  beast::tcp_stream stream(ioc);
  stream.expires_after(std::chrono::seconds(5));
  asio::ip::tcp::resolver resolver(ioc);
  stream.connect(resolver.resolve(host, port));
  http::request<http::empty_body> req(http::verb::post, base + "/api/v1/estop", 11);
  req.set(http::field::host, url->encoded_host_and_port());
  req.set(http::field::user_agent, "jointrig estop");
  if (!token.empty()) req.set(http::field::authorization, "Bearer " + token);
  req.content_length(0);
  http::write(stream, req);
  beast::flat_buffer buffer;
  http::response<http::string_body> res;
  http::read(stream, buffer, res);
  beast::error_code ec;
  stream.socket().shutdown(asio::ip::tcp::socket::shutdown_both, ec);
  if (res.result_int() != 200) {
    std::string message = res.body();
    boost::system::error_code jec;
    const auto doc = boost::json::parse(res.body(), jec);
    if (!jec && doc.is_object()) {
      if (const auto* m = doc.as_object().if_contains("error");
          m != nullptr && m->is_object() && m->as_object().contains("message")) {
        message = boost::json::value_to<std::string>(m->as_object().at("message"));
      }
    }
    throw std::runtime_error(url_text + " answered " + std::to_string(res.result_int()) + ": " +
                             message);
  }
  const auto doc = boost::json::parse(res.body());
  const auto& sup = doc.at("supervisor").as_object();
  const auto& tick = sup.at("tick");
  if (sup.at("state") != "tripped" || !tick.is_number()) {
    throw std::runtime_error(url_text +
                             " took the e-stop, but its loop has not confirmed the "
                             "latch (supervisor: " +
                             boost::json::serialize(sup) + ")");
  }
  return {url_text, tick.to_number<std::uint64_t>()};
}

}  // namespace

Verb add_estop(CLI::App& app, const Common& common) {
  auto args = std::make_shared<EstopArgs>();
  auto* cmd = app.add_subcommand(
      "estop",
      "Press the daemon's e-stop: over its control socket (--socket, or <db>.control.sock when it "
      "exists), else over HTTP (--url); exit 0 only when the latch is confirmed");
  cmd->add_option("--socket", args->socket, "The daemon's control socket");
  cmd->add_option("--db", args->db, "The daemon's database: its default socket is beside it")
      ->capture_default_str();
  cmd->add_option("--url", args->url,
                  "The daemon's URL (default: JOINTRIG_URL, else "
                  "http://127.0.0.1:8080)");
  cmd->add_option("--token", args->token, "Bearer token (default: JOINTRIG_TOKEN)");
  return [args, &common]() {
    // An explicitly named daemon (--socket, --url, JOINTRIG_URL) is the only one tried: a
    // fallback to another daemon could stop the wrong rig.
    const std::string env_url = env_or("JOINTRIG_URL", "");
    const std::string default_socket = ControlSocket::default_path(args->db);
    std::string socket = args->socket;
    std::string url = args->url.empty() ? env_url : args->url;
    if (socket.empty() && url.empty()) {
      std::error_code ec;
      if (std::filesystem::is_socket(default_socket, ec)) {
        socket = default_socket;
      } else {
        url = "http://127.0.0.1:8080";
      }
    }
    const std::string target = socket.empty() ? url : "socket " + socket;
    try {
      const Delivered d =
          socket.empty()
              ? over_http(url, args->token.empty() ? env_or("JOINTRIG_TOKEN", "") : args->token)
              : over_socket(socket);
      if (common.json) {
        print_json({{"delivered", true}, {"via", d.via}, {"tick", d.tick}});
      } else {
        std::cout << "e-stop latched at tick " << d.tick << " (via " << d.via << ")\n";
      }
      return kExitOk;
    } catch (const BadInput&) {
      throw;
    } catch (const std::exception& e) {
      std::cerr << "jointrig estop: THE E-STOP WAS NOT DELIVERED (" << target << "): " << e.what()
                << "\n";
      if (common.json) {
        print_json({{"delivered", false}, {"via", target}, {"error", e.what()}});
      }
      return kExitFailed;
    }
  };
}

}  // namespace jointrig::cli
