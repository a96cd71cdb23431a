#include "web/server.hpp"

#include <fcntl.h>
#include <gtest/gtest.h>
#include <sched.h>
#include <sys/resource.h>
#include <sys/syscall.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <boost/beast/core.hpp>
#include <boost/beast/websocket.hpp>
#include <boost/json.hpp>
#include <cerrno>
#include <condition_variable>
#include <filesystem>
#include <fstream>
#include <future>
#include <mutex>
#include <thread>

#include "rt_core/core/field_error.hpp"
#include "tests/support/http_client.hpp"
#include "tests/web/raw_client.hpp"
#include "web/api_error.hpp"
#include "web/request_guard.hpp"
#include "web/static_files.hpp"

namespace jointrig::web {
namespace {

namespace http = boost::beast::http;

class FakeAuth : public Authenticator {
 public:
  AuthMode auth_mode = AuthMode::tokens;
  bool fail = false;  // verify() throws, as the token store does on a database error
  [[nodiscard]] AuthMode mode() const override { return auth_mode; }
  [[nodiscard]] std::optional<Identity> verify(const std::string& t) const override {
    if (fail) throw std::runtime_error("database is locked");
    if (t == "v") return Identity{Role::viewer, "viewer-token"};
    if (t == "o") return Identity{Role::operator_, "operator-token"};
    if (t == "a") return Identity{Role::admin, "admin-token"};
    return std::nullopt;
  }
};

class ServerTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = std::filesystem::temp_directory_path() /
           ("jointrig-web-" + std::to_string(::getpid()) + "-" +
            ::testing::UnitTest::GetInstance()->current_test_info()->name());
    std::filesystem::create_directories(dir_ / "static" / "js");
    std::ofstream(dir_ / "static" / "index.html") << "<h1>jointrig</h1>";
    std::ofstream(dir_ / "static" / "js" / "app.js") << "export {};";
    std::ofstream(dir_ / "secret.txt") << "do not serve";
    std::filesystem::create_symlink(dir_ / "secret.txt", dir_ / "static" / "link.txt");

    router_.add(http::verb::get, "/api/v1/health", Role::none,
                [](const Request&) { return Response::json(R"({"ok":true})"); });
    router_.add(http::verb::get, "/api/v1/things/{id}", Role::viewer, [](const Request& r) {
      if (r.params.at("id") != "1") throw ApiError::not_found("no thing " + r.params.at("id"));
      return Response::json(R"({"id":1,"caller":")" + r.caller + "\"}");
    });
    router_.add(http::verb::post, "/api/v1/things", Role::operator_, [this](const Request& r) {
      ++handled_;
      const auto v = boost::json::parse(r.body).as_object();
      if (!v.contains("name")) throw ApiError::bad_request("name is required", "name");
      return Response::json(r.body, 201);
    });
    ServerOptions o;
    o.port = 0;
    o.static_dir = dir_ / "static";
    std::filesystem::create_directories(dir_ / "vendor");
    std::ofstream(dir_ / "vendor" / "lib.js") << "// lib";
    o.static_mounts = {{"/vendor/lib/", dir_ / "vendor"}};
    o.body_limit_bytes = 1024;
    configure(o);
    server_ = std::make_unique<HttpServer>(o, router_, auth_, broadcaster_);
    server_->start();
  }
  void TearDown() override {
    server_->stop();
    std::filesystem::remove_all(dir_);
  }
  virtual void configure(ServerOptions& /*o*/) {}
  test::HttpResult get(const std::string& target, const std::string& token = {}) {
    std::map<std::string, std::string> h;
    if (!token.empty()) h["Authorization"] = "Bearer " + token;
    return test::http_request(server_->port(), "GET", target, {}, h);
  }
  static boost::json::object error_of(const test::HttpResult& r) {
    return boost::json::parse(r.body).at("error").as_object();
  }

  std::filesystem::path dir_;
  Router router_;
  FakeAuth auth_;
  Broadcaster broadcaster_;
  std::unique_ptr<HttpServer> server_;
  std::atomic<int> handled_{0};  // calls of POST /api/v1/things
};

TEST_F(ServerTest, PublicRouteAnswersWithoutToken) {
  const auto r = get("/api/v1/health");
  EXPECT_EQ(r.status, 200u);
  EXPECT_EQ(r.body, R"({"ok":true})");
  EXPECT_EQ(r.headers.at("Cache-Control"), "no-store");
}

TEST_F(ServerTest, MissingTokenIs401AndWrongRoleIs403) {
  auto r = get("/api/v1/things/1");
  EXPECT_EQ(r.status, 401u);
  EXPECT_EQ(error_of(r).at("code").as_string(), "unauthorized");
  r = get("/api/v1/things/1", "nonsense");
  EXPECT_EQ(r.status, 401u);
  r = test::http_request(server_->port(), "POST", "/api/v1/things", R"({"name":"x"})",
                         {{"Authorization", "Bearer v"}});
  EXPECT_EQ(r.status, 403u);
  EXPECT_NE(std::string(error_of(r).at("message").as_string()).find("operator"), std::string::npos);
  r = test::http_request(server_->port(), "POST", "/api/v1/things", R"({"name":"x"})",
                         {{"Authorization", "Bearer o"}});
  EXPECT_EQ(r.status, 201u);
}

TEST_F(ServerTest, ErrorsCarryCodeMessageAndField) {
  auto r = test::http_request(server_->port(), "POST", "/api/v1/things", R"({"other":1})",
                              {{"Authorization", "Bearer a"}});
  EXPECT_EQ(r.status, 400u);
  EXPECT_EQ(error_of(r).at("field").as_string(), "name");
  r = get("/api/v1/things/2", "v");
  EXPECT_EQ(r.status, 404u);
  EXPECT_TRUE(error_of(r).at("field").is_null());
  r = get("/api/v1/nowhere", "v");
  EXPECT_EQ(r.status, 404u);
  r = test::http_request(server_->port(), "DELETE", "/api/v1/health");
  EXPECT_EQ(r.status, 405u);
}

TEST_F(ServerTest, OversizedBodyIs413) {
  const auto r = test::http_request(server_->port(), "POST", "/api/v1/things",
                                    std::string(4096, 'x'), {{"Authorization", "Bearer o"}});
  EXPECT_EQ(r.status, 413u);
  EXPECT_EQ(error_of(r).at("code").as_string(), "payload_too_large");
}

TEST_F(ServerTest, ServesStaticFilesButNothingOutsideTheFolder) {
  auto r = get("/");
  EXPECT_EQ(r.status, 200u);
  EXPECT_EQ(r.body, "<h1>jointrig</h1>");
  r = get("/vendor/lib/lib.js");
  EXPECT_EQ(r.status, 200u);
  EXPECT_EQ(r.body, "// lib");
  EXPECT_EQ(get("/vendor/lib/../../secret.txt").status, 404u);
  r = get("/js/app.js");
  EXPECT_EQ(r.status, 200u);
  EXPECT_EQ(r.headers.at("Content-Type"), "text/javascript; charset=utf-8");
  for (const std::string bad : {"/../secret.txt", "/%2e%2e/secret.txt", "/js/..%2f..%2fsecret.txt",
                                "/link.txt", "/%00", "/js\\..\\..\\secret.txt"}) {
    r = get(bad);
    EXPECT_EQ(r.status, 404u) << bad;
    EXPECT_EQ(r.body.find("do not serve"), std::string::npos) << bad;
  }
}

TEST_F(ServerTest, WebSocketReceivesBroadcasts) {
  std::vector<std::string> got;
  std::thread reader(
      [&] { got = test::websocket_read(server_->port(), "/api/v1/stream?token=v", 2); });
  for (int i = 0; i < 200 && broadcaster_.sessions() == 0; ++i) {
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  ASSERT_EQ(broadcaster_.sessions(), 1u);
  broadcaster_.publish("one");
  broadcaster_.publish("two");
  reader.join();
  EXPECT_EQ(got, (std::vector<std::string>{"one", "two"}));
}

TEST(ServerBind, RefusesNonLoopbackWithoutTokenMode) {
  Router router;
  FakeAuth auth;
  auth.auth_mode = AuthMode::none;
  Broadcaster b;
  ServerOptions o;
  o.address = "0.0.0.0";
  o.port = 0;
  HttpServer s(o, router, auth, b);
  try {
    s.start();
    FAIL() << "expected a refusal";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("without access tokens"), std::string::npos);
  }
}

// Token mode with no token at all (the last one revoked) still refuses anonymous callers; it
// does not fall back to "everyone is admin", on loopback or elsewhere.
TEST(ServerBind, TokenModeWithZeroTokensGivesNoRights) {
  Router router;
  router.add(http::verb::get, "/api/v1/secret", Role::viewer,
             [](const Request&) { return Response::json("{}"); });
  struct ZeroTokens : Authenticator {
    [[nodiscard]] AuthMode mode() const override { return AuthMode::tokens; }
    [[nodiscard]] std::optional<Identity> verify(const std::string&) const override {
      return std::nullopt;
    }
  } auth;
  Broadcaster b;
  ServerOptions o;
  o.address = "0.0.0.0";
  o.port = 0;
  o.insecure_plaintext = true;  // plain HTTP on 0.0.0.0 needs it (TLS is another test's)
  HttpServer s(o, router, auth, b);
  s.start();
  EXPECT_EQ(test::http_request(s.port(), "GET", "/api/v1/secret").status, 401u);
}

TEST(Router, QueryDecodingRejectsMalformedEscapes) {
  EXPECT_EQ(parse_query("a=1&b=x%20y+z").at("b"), "x y z");
  EXPECT_EQ(parse_query("a=1&b=x%20y+z").at("a"), "1");
  EXPECT_EQ(parse_query("k%2B=%2B&&flag").at("k+"), "+");
  EXPECT_EQ(parse_query("k%2B=%2B&&flag").at("flag"), "");
  EXPECT_EQ(parse_query("").size(), 0u);
  const auto field_of = [](const std::string& q) {
    try {
      (void)parse_query(q);
    } catch (const ApiError& e) {
      EXPECT_EQ(e.status, 400u);
      return e.field;
    }
    return std::string("(accepted)");
  };
  EXPECT_EQ(field_of("a=%zz"), "a");
  EXPECT_EQ(field_of("a=1&b=%2"), "b");
  EXPECT_EQ(field_of("x%20y=%"), "x y");
  EXPECT_EQ(field_of("a=1&a=1"), "a");
  EXPECT_EQ(field_of("a+b=1&a%20b=2"), "a b");  // the same key once decoded
}

// The router reads a FieldError's field(), not its message: a message that does not start with
// the field still gives the field.
TEST(Router, AFieldErrorIsA400NamingItsField) {
  Router router;
  router.add(boost::beast::http::verb::get, "/x", Role::none, [](const Request&) -> Response {
    throw FieldError("limit", "at most 1000 items at a time");
  });
  Request request;
  request.path = "/x";
  const Response r = router.dispatch(request);
  EXPECT_EQ(r.status, 400u);
  const auto e = boost::json::parse(r.body).at("error");
  EXPECT_EQ(e.at("code").as_string(), "bad_request");
  EXPECT_EQ(e.at("field").as_string(), "limit");
  EXPECT_EQ(e.at("message").as_string(), "at most 1000 items at a time");
}

TEST(Router, PercentDecodingOfAPathKeepsThePlus) {
  EXPECT_EQ(percent_decode("/a%20b+c", false), "/a b+c");
  EXPECT_EQ(percent_decode("a+b", true), "a b");
  EXPECT_FALSE(percent_decode("/a%2", false).has_value());
  EXPECT_FALSE(percent_decode("/a%g0", false).has_value());
}

// --- Hardening against browsers and hostile clients (issue 12, "The web API") ---------------

using test::raw_body;
using test::raw_status;
using test::RawConnection;

std::string host_header(unsigned short port) {
  return "127.0.0.1:" + std::to_string(port);
}

TEST_F(ServerTest, ForeignHostIs421AndMissingHostIs400) {
  auto r = test::http_request(server_->port(), "GET", "/api/v1/health", {},
                              {{"Host", "rebind.evil.example:" + std::to_string(server_->port())}});
  EXPECT_EQ(r.status, 421u);
  EXPECT_EQ(error_of(r).at("code").as_string(), "misdirected_request");
  for (const std::string ok : {"localhost", "LOCALHOST:8080", "127.0.0.1", "127.0.0.1:1"}) {
    EXPECT_EQ(
        test::http_request(server_->port(), "GET", "/api/v1/health", {}, {{"Host", ok}}).status,
        200u)
        << ok;
  }
  EXPECT_EQ(test::http_request(server_->port(), "GET", "/", {}, {{"Host", "10.0.0.1"}}).status,
            421u);
  RawConnection c(server_->port());
  c.send("GET /api/v1/health HTTP/1.1\r\n\r\n");
  EXPECT_EQ(raw_status(c.receive()), 400u);
}

class NamedServerTest : public ServerTest {
 protected:
  void configure(ServerOptions& o) override {
    o.host_names = {"rig-3.lab.example"};
    o.allowed_origins = {"https://portal.lab.example/"};
  }
};

TEST_F(NamedServerTest, ConfiguredNamesAndOriginsAreAccepted) {
  EXPECT_EQ(test::http_request(server_->port(), "GET", "/api/v1/health", {},
                               {{"Host", "Rig-3.lab.example:8080"}})
                .status,
            200u);
  const auto r =
      test::http_request(server_->port(), "POST", "/api/v1/things", R"({"name":"x"})",
                         {{"Authorization", "Bearer o"}, {"Origin", "https://portal.lab.example"}});
  EXPECT_EQ(r.status, 201u);
}

TEST_F(ServerTest, BodyThatIsNotJsonIs415AndNeverReachesTheHandler) {
  for (const std::string type :
       {"text/plain", "application/x-www-form-urlencoded", "multipart/form-data; boundary=x"}) {
    const auto r = test::http_request(server_->port(), "POST", "/api/v1/things", R"({"name":"x"})",
                                      {{"Authorization", "Bearer o"}, {"Content-Type", type}});
    EXPECT_EQ(r.status, 415u) << type;
    EXPECT_EQ(error_of(r).at("code").as_string(), "unsupported_media_type");
  }
  EXPECT_EQ(handled_.load(), 0);
  const auto r = test::http_request(
      server_->port(), "POST", "/api/v1/things", R"({"name":"x"})",
      {{"Authorization", "Bearer o"}, {"Content-Type", "Application/JSON; charset=utf-8"}});
  EXPECT_EQ(r.status, 201u);
}

TEST_F(ServerTest, ForeignOriginMayNotMutateButSameOriginMay) {
  auto r = test::http_request(server_->port(), "POST", "/api/v1/things", R"({"name":"x"})",
                              {{"Authorization", "Bearer o"}, {"Origin", "http://evil.example"}});
  EXPECT_EQ(r.status, 403u);
  EXPECT_EQ(error_of(r).at("code").as_string(), "forbidden_origin");
  r = test::http_request(server_->port(), "POST", "/api/v1/things", R"({"name":"x"})",
                         {{"Authorization", "Bearer o"}, {"Origin", "null"}});
  EXPECT_EQ(r.status, 403u);
  EXPECT_EQ(handled_.load(), 0);
  r = test::http_request(server_->port(), "POST", "/api/v1/things", R"({"name":"x"})",
                         {{"Authorization", "Bearer o"},
                          {"Host", host_header(server_->port())},
                          {"Origin", "http://" + host_header(server_->port())}});
  EXPECT_EQ(r.status, 201u);
  // Reads are not mutations (and the browser keeps a foreign page from reading the answer).
  EXPECT_EQ(test::http_request(server_->port(), "GET", "/api/v1/health", {},
                               {{"Origin", "http://evil.example"}})
                .status,
            200u);
}

// With authentication off (loopback), a page on another site must not drive the daemon: a
// "simple" cross-site POST (text/plain, no preflight) is refused before any handler runs.
class NoAuthServerTest : public ServerTest {
 protected:
  void SetUp() override {
    auth_.auth_mode = AuthMode::none;
    ServerTest::SetUp();
  }
};

TEST_F(NoAuthServerTest, CrossSiteSimplePostIsRefused) {
  auto r = test::http_request(server_->port(), "POST", "/api/v1/things", R"({"name":"x"})",
                              {{"Content-Type", "text/plain"}, {"Origin", "http://evil.example"}});
  EXPECT_EQ(r.status, 403u);
  r = test::http_request(server_->port(), "POST", "/api/v1/things", R"({"name":"x"})",
                         {{"Content-Type", "text/plain"}});
  EXPECT_EQ(r.status, 415u);
  EXPECT_EQ(handled_.load(), 0);
  r = test::http_request(server_->port(), "POST", "/api/v1/things", R"({"name":"x"})");
  EXPECT_EQ(r.status, 201u);
}

TEST_F(ServerTest, EveryAnswerCarriesTheSecurityHeaders) {
  for (const std::string target :
       {"/", "/js/app.js", "/api/v1/health", "/api/v1/things/1", "/nowhere"}) {
    const auto r = get(target);
    EXPECT_NE(r.headers.at("Content-Security-Policy").find("default-src 'self'"), std::string::npos)
        << target;
    EXPECT_NE(r.headers.at("Content-Security-Policy").find("frame-ancestors 'none'"),
              std::string::npos);
    EXPECT_EQ(r.headers.at("X-Frame-Options"), "DENY");
    EXPECT_EQ(r.headers.at("X-Content-Type-Options"), "nosniff");
    EXPECT_EQ(r.headers.at("Referrer-Policy"), "no-referrer");
  }
  const auto r = test::http_request(server_->port(), "GET", "/", {}, {{"Host", "evil.example"}});
  EXPECT_EQ(r.headers.at("X-Frame-Options"), "DENY");
}

namespace websocket = boost::beast::websocket;

// A WebSocket to the server, its handshake with `origin` (none if empty); the handshake's
// status in `status`.
std::unique_ptr<websocket::stream<boost::beast::tcp_stream>> open_stream(
    boost::asio::io_context& ioc, unsigned short port, const std::string& origin,
    unsigned& status) {
  auto ws = std::make_unique<websocket::stream<boost::beast::tcp_stream>>(ioc);
  boost::beast::get_lowest_layer(*ws).connect({boost::asio::ip::make_address("127.0.0.1"), port});
  ws->set_option(websocket::stream_base::decorator([origin](websocket::request_type& req) {
    if (!origin.empty()) req.set(http::field::origin, origin);
  }));
  websocket::response_type res;
  boost::beast::error_code ec;
  ws->handshake(res, host_header(port), "/api/v1/stream?token=v", ec);
  status = res.result_int();
  return ws;
}

TEST_F(ServerTest, WebSocketFromForeignOriginIsRefused) {
  boost::asio::io_context ioc;
  unsigned status = 0;
  (void)open_stream(ioc, server_->port(), "http://evil.example", status);
  EXPECT_EQ(status, 403u);
  EXPECT_EQ(broadcaster_.sessions(), 0u);
  (void)open_stream(ioc, server_->port(), "http://" + host_header(server_->port()), status);
  EXPECT_EQ(status, 101u);
}

TEST_F(ServerTest, WebSocketClosesOnAnOversizedInboundMessage) {
  boost::asio::io_context ioc;
  unsigned status = 0;
  auto ws = open_stream(ioc, server_->port(), "", status);
  ASSERT_EQ(status, 101u);
  for (int i = 0; i < 500 && broadcaster_.sessions() == 0; ++i) {
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  ASSERT_EQ(broadcaster_.sessions(), 1u);
  boost::beast::error_code ec;
  ws->write(boost::asio::buffer(std::string(std::size_t{64} * 1024, 'x')), ec);
  // The server fails the message (close code 1009) and drops the session; the client sees the
  // close frame or, still writing, a reset.
  for (int i = 0; i < 500 && broadcaster_.sessions() != 0; ++i) {
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  EXPECT_EQ(broadcaster_.sessions(), 0u);
  boost::beast::flat_buffer buffer;
  if (!ec && broadcaster_.sessions() == 0) ws->read(buffer, ec);  // else it would wait forever
  EXPECT_TRUE(ec);
  if (ec == websocket::error::closed) {
    EXPECT_EQ(ws->reason().code, websocket::close_code::too_big);
  }
}

TEST_F(ServerTest, TokenIsCheckedBeforeTheBodyIsRead) {
  RawConnection c(server_->port());
  // A large declared body that never comes: the answer must not wait for it.
  c.send(
      "POST /api/v1/things HTTP/1.1\r\nHost: 127.0.0.1\r\nContent-Type: application/json\r\n"
      "Content-Length: 1000\r\n\r\n");
  auto answer = c.receive();
  EXPECT_EQ(raw_status(answer), 401u) << answer;
  RawConnection bad(server_->port());
  bad.send(
      "POST /api/v1/things HTTP/1.1\r\nHost: 127.0.0.1\r\nContent-Type: application/json\r\n"
      "Authorization: Bearer nonsense\r\nContent-Length: 1000\r\n\r\n");
  answer = bad.receive();
  EXPECT_EQ(raw_status(answer), 401u) << answer;
}

// The header is screened first, so a client that asks (Expect: 100-continue, as curl does for
// larger bodies) gets the go-ahead, or the refusal, before it sends the body.
TEST_F(ServerTest, ExpectContinueGetsTheGoAheadAfterTheHeaderPassed) {
  RawConnection c(server_->port());
  const std::string body = R"({"name":"x"})";
  c.send(
      "POST /api/v1/things HTTP/1.1\r\nHost: 127.0.0.1\r\nContent-Type: application/json\r\n"
      "Authorization: Bearer o\r\nExpect: 100-continue\r\nContent-Length: " +
      std::to_string(body.size()) + "\r\n\r\n");
  std::string answer = c.receive();
  EXPECT_EQ(raw_status(answer), 100u) << answer;
  c.send(body);
  answer = c.receive();
  EXPECT_EQ(raw_status(answer), 201u) << answer;
  RawConnection refused(server_->port());
  refused.send(
      "POST /api/v1/things HTTP/1.1\r\nHost: 127.0.0.1\r\nContent-Type: text/plain\r\n"
      "Authorization: Bearer o\r\nExpect: 100-continue\r\nContent-Length: 12\r\n\r\n");
  EXPECT_EQ(raw_status(refused.receive()), 415u);
}

TEST_F(ServerTest, QueryTokenIsAcceptedOnlyOnTheWebSocketUpgrade) {
  EXPECT_EQ(get("/api/v1/things/1?token=v").status, 401u);
  EXPECT_EQ(get("/api/v1/things/1", "v").status, 200u);
}

class CappedServerTest : public ServerTest {
 protected:
  void configure(ServerOptions& o) override { o.max_connections_per_client = 2; }
};

TEST_F(CappedServerTest, ConnectionsOverThePerClientCapAre503) {
  test::LogCapture log;
  std::vector<std::unique_ptr<RawConnection>> idle;
  for (int i = 0; i < 2; ++i) {
    idle.push_back(std::make_unique<RawConnection>(server_->port()));
    // The session is up once it answers; it then waits for the next request.
    idle.back()->send("GET /api/v1/health HTTP/1.1\r\nHost: 127.0.0.1\r\n\r\n");
    ASSERT_EQ(raw_status(idle.back()->receive()), 200u);
  }
  RawConnection third(server_->port());
  third.send("GET /api/v1/health HTTP/1.1\r\nHost: 127.0.0.1\r\n\r\n");
  const std::string answer = third.receive();
  EXPECT_EQ(raw_status(answer), 503u) << answer;
  EXPECT_NE(answer.find("Retry-After: 1"), std::string::npos);
  EXPECT_EQ(log.count("refused 1 connection(s), the latest from 127.0.0.1"), 1u) << log.text();
  idle.clear();
  // Once the idle ones are gone, a new connection is served (their sessions end on EOF).
  unsigned status = 0;
  for (int i = 0; i < 500 && status != 200; ++i) {
    status = get("/api/v1/health").status;
    if (status != 200) std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  EXPECT_EQ(status, 200u);
}

class ThrottledServerTest : public ServerTest {
 protected:
  void configure(ServerOptions& o) override {
    o.auth_failures_allowed = 3;
    o.auth_block_initial = std::chrono::seconds(60);
  }
};

TEST_F(ThrottledServerTest, RepeatedFailedAuthenticationIsBlockedAndLogged) {
  test::LogCapture log;
  for (int i = 0; i < 3; ++i) EXPECT_EQ(get("/api/v1/things/1", "guess").status, 401u);
  // Blocked now, even with a good token; the anonymous public routes still answer.
  const auto r = get("/api/v1/things/1", "v");
  EXPECT_EQ(r.status, 429u);
  EXPECT_EQ(r.headers.at("Retry-After"), "60");
  EXPECT_EQ(error_of(r).at("code").as_string(), "too_many_requests");
  EXPECT_EQ(get("/api/v1/health").status, 200u);
  EXPECT_EQ(log.count("failed authentication from 127.0.0.1"), 3u) << log.text();
  EXPECT_EQ(log.count("127.0.0.1 blocked from authenticating for 60 s"), 1u) << log.text();
}

TEST(AuthThrottle, BlocksDoubleUpToTheMaximumAndExpire) {
  AuthThrottle t({2, std::chrono::seconds(60), std::chrono::seconds(1), std::chrono::seconds(3)});
  const auto a = boost::asio::ip::make_address("192.0.2.7");
  const auto other = boost::asio::ip::make_address("192.0.2.8");
  auto now = AuthThrottle::Clock::now();
  EXPECT_FALSE(t.failed(a, now));
  EXPECT_EQ(t.failed(a, now), std::chrono::seconds(1));
  EXPECT_EQ(t.blocked(a, now), std::chrono::seconds(1));
  EXPECT_FALSE(t.blocked(other, now));
  now += std::chrono::seconds(2);
  EXPECT_FALSE(t.blocked(a, now));
  EXPECT_FALSE(t.failed(a, now));
  EXPECT_EQ(t.failed(a, now), std::chrono::seconds(2));
  EXPECT_FALSE(t.failed(a, now));
  EXPECT_EQ(t.failed(a, now), std::chrono::seconds(3));  // capped
  t.succeeded(a);
  EXPECT_FALSE(t.blocked(a, now));
  // One IPv6 /64 is one client.
  const auto v6a = boost::asio::ip::make_address("2001:db8::1");
  const auto v6b = boost::asio::ip::make_address("2001:db8::2");
  EXPECT_FALSE(t.failed(v6a, now));
  EXPECT_TRUE(t.failed(v6b, now));
}

TEST(RequestGuard, HostAndOriginRules) {
  const auto loop = boost::asio::ip::make_address("127.0.0.1");
  const auto any = boost::asio::ip::make_address("0.0.0.0");
  EXPECT_TRUE(host_allowed("127.0.0.1:8080", loop, {}));
  EXPECT_TRUE(host_allowed("localhost", loop, {}));
  EXPECT_FALSE(host_allowed("127.0.0.2", loop, {}));
  EXPECT_FALSE(host_allowed("evil.example", loop, {}));
  EXPECT_FALSE(host_allowed("127.0.0.1:80x", loop, {}));
  EXPECT_FALSE(host_allowed("", loop, {}));
  EXPECT_TRUE(host_allowed("10.1.2.3:8080", any, {}));
  EXPECT_TRUE(host_allowed("[::1]:8080", boost::asio::ip::make_address("::1"), {}));
  EXPECT_FALSE(host_allowed("rig.lab", any, {}));
  EXPECT_TRUE(host_allowed("RIG.lab:8080", any, {"rig.lab"}));
  EXPECT_TRUE(origin_allowed("http://127.0.0.1:8080", "127.0.0.1:8080", {}));
  EXPECT_TRUE(origin_allowed("http://rig.lab", "rig.lab:80", {}));
  EXPECT_FALSE(origin_allowed("https://127.0.0.1:8080", "127.0.0.1:8080", {}));
  // Over TLS the own origin is https (and http is foreign).
  EXPECT_TRUE(origin_allowed("https://127.0.0.1:8443", "127.0.0.1:8443", {}, true));
  EXPECT_FALSE(origin_allowed("http://127.0.0.1:8443", "127.0.0.1:8443", {}, true));
  EXPECT_FALSE(origin_allowed("http://127.0.0.1:8081", "127.0.0.1:8080", {}));
  EXPECT_TRUE(origin_allowed("https://portal.lab", "127.0.0.1:8080", {"https://portal.lab/"}));
  EXPECT_TRUE(is_json_media_type("application/json;charset=utf-8"));
  EXPECT_FALSE(is_json_media_type("application/jsonx"));
  EXPECT_FALSE(is_json_media_type("text/plain; application/json"));
}

// A database error in the token store (SQLite::Exception is a std::runtime_error) must not end
// the process: it is a 500 with the JSON error body, and the server goes on answering.
TEST_F(ServerTest, ErrorWhileAuthenticatingIs500AndTheServerLives) {
  auth_.fail = true;
  const auto r = get("/api/v1/things/1", "v");
  EXPECT_EQ(r.status, 500u);
  EXPECT_EQ(error_of(r).at("code").as_string(), "internal");
  EXPECT_NE(std::string(error_of(r).at("message").as_string()).find("database is locked"),
            std::string::npos);
  auth_.fail = false;
  EXPECT_EQ(get("/api/v1/things/1", "v").status, 200u);
}

TEST_F(ServerTest, InvalidUtf8IsNotEchoedRaw) {
  const auto r = get("/api/v1/no%FF%C0%AFwhere");
  EXPECT_EQ(r.status, 404u);
  boost::system::error_code ec;
  const auto v = boost::json::parse(r.body, ec);  // Boost.JSON rejects invalid UTF-8
  ASSERT_FALSE(ec) << r.body;
  EXPECT_NE(std::string(v.at("error").at("message").as_string()).find("\xEF\xBF\xBD"),
            std::string::npos);
  const Response e = error_response(400, "bad_request", "a\xE2\x82", "ch\xFF");
  EXPECT_FALSE(boost::json::parse(e.body, ec).is_null()) << e.body;
  EXPECT_FALSE(ec);
  EXPECT_NE(e.body.find("\xE2\x82\xAC"), std::string::npos - 1);  // no accidental euro sign
  EXPECT_EQ(e.body.find("\xE2\x82\""), std::string::npos);
}

TEST_F(ServerTest, MalformedHttpIsAnswered400Or431) {
  RawConnection garbage(server_->port());
  garbage.send("GARBAGE\r\n\r\n");
  std::string answer = garbage.receive();
  EXPECT_EQ(raw_status(answer), 400u) << answer;
  EXPECT_EQ(boost::json::parse(raw_body(answer)).at("error").at("code").as_string(), "bad_request");
  RawConnection big(server_->port());
  big.send("GET / HTTP/1.1\r\nHost: 127.0.0.1\r\nX-Big: " +
           std::string(std::size_t{16} * 1024, 'a') + "\r\n\r\n");
  answer = big.receive();
  EXPECT_EQ(raw_status(answer), 431u) << answer.substr(0, 200);
}

int open_descriptors() {
  int n = 0;
  for ([[maybe_unused]] const auto& e : std::filesystem::directory_iterator("/proc/self/fd")) ++n;
  return n;
}

// When accept() fails for want of descriptors, the listener logs once and retries on a timer
// (it spun a core before, silently), and serves again once descriptors are free.
// Handlers that hold their thread until the test opens the gate.
class Gate {
 public:
  void wait() {
    std::unique_lock lock(mutex_);
    ++waiting_;
    changed_.notify_all();
    changed_.wait(lock, [this] { return open_; });
  }
  /// Waits (at most 10 s) until `n` handlers hold their threads.
  bool wait_for_waiting(int n) {
    std::unique_lock lock(mutex_);
    return changed_.wait_for(lock, std::chrono::seconds(10), [&] { return waiting_ >= n; });
  }
  void open() {
    const std::lock_guard lock(mutex_);
    open_ = true;
    changed_.notify_all();
  }

 private:
  std::mutex mutex_;
  std::condition_variable changed_;
  int waiting_ = 0;
  bool open_ = false;
};

class LaneServerTest : public ServerTest {
 protected:
  void configure(ServerOptions& o) override {
    o.analysis_concurrency = 2;
    o.analysis_retry_after = std::chrono::seconds(3);
    router_.add(
        http::verb::post, "/api/v1/analysis/{kind}", Role::viewer,
        [this](const Request&) {
          gate_.wait();
          return Response::json(R"({"analysed":true})");
        },
        {}, Lane::analysis);
    router_.add(
        http::verb::get, "/api/v1/slow", Role::viewer,
        [this](const Request&) {
          gate_.wait();
          return Response::json("{}");
        },
        {}, Lane::work);
    router_.add(
        http::verb::post, "/api/v1/estop", Role::viewer,
        [this](const Request&) {
          estops_.fetch_add(1);
          return Response::json(R"({"estop":true})");
        },
        {}, Lane::estop);
    // A health or abort that takes long (a slow store) holds the urgent thread.
    router_.add(
        http::verb::get, "/api/v1/slow-health", Role::viewer,
        [this](const Request&) {
          gate_.wait();
          return Response::json("{}");
        },
        {}, Lane::urgent);
  }
  void TearDown() override {
    gate_.open();  // whatever the test left waiting
    for (auto& c : callers_) c.wait();
    ServerTest::TearDown();
  }
  // Starts a request on its own thread.
  void start(const std::string& method, const std::string& target) {
    callers_.push_back(std::async(std::launch::async, [this, method, target] {
      return test::http_request(server_->port(), method, target, {},
                                {{"Authorization", "Bearer v"}});
    }));
  }
  test::HttpResult estop() {
    return test::http_request(server_->port(), "POST", "/api/v1/estop", {},
                              {{"Authorization", "Bearer v"}});
  }

  Gate gate_;
  std::atomic<int> estops_{0};
  std::vector<std::future<test::HttpResult>> callers_;
};

TEST_F(LaneServerTest, AFullAnalysisPoolAnswers503WithRetryAfter) {
  start("POST", "/api/v1/analysis/drivability");
  start("POST", "/api/v1/analysis/drivability");
  ASSERT_TRUE(gate_.wait_for_waiting(2));
  auto third = std::async(std::launch::async, [this] {
    return test::http_request(server_->port(), "POST", "/api/v1/analysis/drivability", {},
                              {{"Authorization", "Bearer v"}});
  });
  if (third.wait_for(std::chrono::seconds(5)) != std::future_status::ready) {
    gate_.open();
    FAIL() << "the third analysis waited instead of being refused";
  }
  const auto r = third.get();
  EXPECT_EQ(r.status, 503u) << r.body;
  EXPECT_EQ(r.headers.at("Retry-After"), "3");
  EXPECT_EQ(error_of(r).at("code").as_string(), "unavailable");
  EXPECT_NE(std::string(error_of(r).at("message").as_string()).find("http.analysis_concurrency"),
            std::string::npos);
  gate_.open();
  for (auto& c : callers_) EXPECT_EQ(c.get().status, 200u);
  callers_.clear();
  // The slots are free again.
  EXPECT_EQ(test::http_request(server_->port(), "POST", "/api/v1/analysis/bode", {},
                               {{"Authorization", "Bearer v"}})
                .status,
            200u);
}

// Eight parallel analyses and eight slow requests hold every analysis and work thread (before
// the lanes, they held both I/O threads and the e-stop waited for them). The bound is generous:
// this is a functional test, the latency is measured by scripts/bench-estop.
TEST_F(LaneServerTest, EstopIsAnsweredWhileAnalysisAndWorkThreadsAreSaturated) {
  for (int i = 0; i < 8; ++i) start("POST", "/api/v1/analysis/drivability");
  for (int i = 0; i < 8; ++i) start("GET", "/api/v1/slow");
  ASSERT_TRUE(gate_.wait_for_waiting(2));  // (2 analysis + 2 work threads, once they all run)
  auto answer = std::async(std::launch::async, [this] { return estop(); });
  const bool answered = answer.wait_for(std::chrono::seconds(5)) == std::future_status::ready;
  gate_.open();
  ASSERT_TRUE(answered) << "the e-stop waited for the analysis flood";
  EXPECT_EQ(answer.get().status, 200u);
  EXPECT_EQ(estops_.load(), 1);
  EXPECT_EQ(get("/api/v1/health").status, 200u);
}

// Health and abort share the urgent thread; the e-stop does not wait for them (before, all three
// were one lane, and eight parallel health requests queued ahead of an e-stop).
TEST_F(LaneServerTest, EstopIsAnsweredWhileTheUrgentThreadIsHeld) {
  for (int i = 0; i < 4; ++i) start("GET", "/api/v1/slow-health");
  ASSERT_TRUE(gate_.wait_for_waiting(1));  // the one urgent thread is held, three wait behind
  auto answer = std::async(std::launch::async, [this] { return estop(); });
  const bool answered = answer.wait_for(std::chrono::seconds(5)) == std::future_status::ready;
  gate_.open();
  ASSERT_TRUE(answered) << "the e-stop waited for the urgent lane's health requests";
  EXPECT_EQ(answer.get().status, 200u);
  EXPECT_EQ(estops_.load(), 1);
}

// The thread ids of this process whose name (/proc/self/task/<tid>/comm) is `name`.
std::vector<pid_t> threads_named(const std::string& name) {
  std::vector<pid_t> out;
  for (const auto& e : std::filesystem::directory_iterator("/proc/self/task")) {
    std::ifstream comm(e.path() / "comm");
    std::string line;
    std::getline(comm, line);
    if (line == name) out.push_back(static_cast<pid_t>(std::stol(e.path().filename().string())));
  }
  return out;
}

std::vector<pid_t> wait_for_threads(const std::string& name, std::size_t count) {
  for (int i = 0; i < 200; ++i) {
    auto found = threads_named(name);
    if (found.size() >= count) return found;
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  return threads_named(name);
}

// Whether this process may raise a thread's priority (nice -10): root or CAP_SYS_NICE or an
// RLIMIT_NICE that allows it. Tried on a thread of its own.
bool may_raise_priority() {
  bool ok = false;
  std::thread([&] {
    const auto tid = static_cast<id_t>(::syscall(SYS_gettid));
    ok = ::setpriority(PRIO_PROCESS, tid, -10) == 0;
  }).join();
  return ok;
}

// The CPU stands in the lanes' order: analysis SCHED_IDLE (or nice 19), the e-stop's thread
// SCHED_FIFO 1, the urgent and I/O threads above the work threads where permitted. Without it the
// analysis pool shares the cores with the e-stop as an equal (bench-estop: p99 61 ms under the
// flood).
TEST_F(LaneServerTest, AnalysisThreadsAreIdlePriorityAndTheUrgentThreadIsAboveTheWork) {
  const auto analysis = wait_for_threads("http-analysis", 2);
  const auto urgent = wait_for_threads("http-urgent", 1);
  const auto estop = wait_for_threads("http-estop", 1);
  ASSERT_EQ(estop.size(), 1u);
  const auto work = wait_for_threads("http-work", 2);
  const auto io = wait_for_threads("http-io", 2);
  ASSERT_EQ(analysis.size(), 2u);
  ASSERT_EQ(urgent.size(), 1u);
  ASSERT_EQ(work.size(), 2u);
  ASSERT_EQ(io.size(), 2u);
  for (const pid_t tid : analysis) {
    const int policy = ::sched_getscheduler(tid);
    errno = 0;
    const int nice = ::getpriority(PRIO_PROCESS, static_cast<id_t>(tid));
    EXPECT_TRUE(policy == SCHED_IDLE || nice == 19) << "policy " << policy << ", nice " << nice;
  }
  // The work threads keep the priority they were started with (the test's own, e.g. under nice).
  const int base = ::getpriority(PRIO_PROCESS, static_cast<id_t>(::syscall(SYS_gettid)));
  EXPECT_EQ(::sched_getscheduler(work[0]), SCHED_OTHER);
  EXPECT_EQ(::getpriority(PRIO_PROCESS, static_cast<id_t>(work[0])), base);
  // The e-stop's thread: SCHED_FIFO 1 where permitted (root or CAP_SYS_NICE), as the control
  // socket's.
  if (may_raise_priority()) {
    EXPECT_EQ(::sched_getscheduler(estop[0]), SCHED_FIFO);
    sched_param param{};
    ASSERT_EQ(::sched_getparam(estop[0], &param), 0);
    EXPECT_EQ(param.sched_priority, 1);
  }
  for (const pid_t tid : {urgent[0], io[0], io[1]}) {
    const int nice = ::getpriority(PRIO_PROCESS, static_cast<id_t>(tid));
    if (may_raise_priority()) {
      EXPECT_EQ(nice, -10) << "thread " << tid;
    } else {
      EXPECT_EQ(nice, base) << "thread " << tid;
    }
  }
}

// A body of `parts` parts of 256 kB each, streamed.
class BigBody : public BodyStream {
 public:
  explicit BigBody(int parts) : left_(parts) {}
  bool next(std::string& out) override {
    out.append(std::size_t{256} * 1024, 'x');
    return --left_ > 0;
  }

 private:
  int left_;
};

class StreamingServerTest : public ServerTest {
 protected:
  void configure(ServerOptions& o) override {
    o.write_timeout = std::chrono::seconds(1);
    router_.add(http::verb::get, "/api/v1/big", Role::none, [](const Request&) {
      Response r{200, "text/plain", {}, {}};
      r.stream = std::make_shared<BigBody>(kParts);  // far more than the socket buffers hold
      return r;
    });
  }
  static constexpr int kParts = 128;  // 32 MB
  static constexpr std::size_t kBodyBytes = std::size_t{kParts} * 256 * 1024;
};

// Reads slowly (at most 800 kB each 100 ms: the whole takes about 4 s, four write timeouts)
// and still gets every byte: the timer measures progress, not the whole write.
TEST_F(StreamingServerTest, ASlowButSteadyReaderGetsTheWholeBody) {
  RawConnection c(server_->port());
  c.send("GET /api/v1/big HTTP/1.1\r\nHost: 127.0.0.1\r\nConnection: close\r\n\r\n");
  std::string got;
  std::size_t since_pause = 0;
  for (;;) {
    const std::string part = c.receive_some(std::size_t{64} * 1024);
    if (part.empty()) break;
    got += part;
    since_pause += part.size();
    if (since_pause >= std::size_t{800} * 1024) {
      since_pause = 0;
      std::this_thread::sleep_for(std::chrono::milliseconds(100));
    }
  }
  ASSERT_EQ(raw_status(got), 200u);
  EXPECT_NE(got.find("Transfer-Encoding: chunked"), std::string::npos);
  // The chunked body ends with the last chunk, and every 'x' arrived.
  EXPECT_EQ(got.substr(got.size() - 5), "0\r\n\r\n");
  const auto body = got.begin() + static_cast<std::ptrdiff_t>(got.find("\r\n\r\n"));
  EXPECT_EQ(static_cast<std::size_t>(std::count(body, got.end(), 'x')), kBodyBytes);
}

// A client that stops reading is dropped after the write timeout (1 s here), and logged.
TEST_F(StreamingServerTest, AReaderThatStopsIsDroppedAfterTheWriteTimeout) {
  test::LogCapture log;
  RawConnection c(server_->port());
  c.send("GET /api/v1/big HTTP/1.1\r\nHost: 127.0.0.1\r\n\r\n");
  bool dropped = false;
  for (int i = 0; i < 100 && !dropped; ++i) {
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
    dropped = log.count("made no progress in 1 s") > 0;
  }
  EXPECT_TRUE(dropped) << log.text();
  // What it then reads ends short of the whole body.
  const std::string got = c.receive(std::chrono::seconds(2));
  EXPECT_LT(static_cast<std::size_t>(std::count(got.begin(), got.end(), 'x')), kBodyBytes);
  EXPECT_EQ(get("/api/v1/health").status, 200u);
}

TEST(ServerAccept, RunningOutOfDescriptorsIsLoggedOnceAndRecovers) {
#if defined(__SANITIZE_ADDRESS__)
  // The sanitizer runtime needs descriptors of its own: UBSan's vptr check probes memory through
  // a pipe(), which fails here by design and is then reported as an invalid vptr inside Asio.
  // The release preset runs this test.
  GTEST_SKIP() << "needs free descriptors for the sanitizer runtime; runs in the release preset";
#endif
  test::LogCapture log;
  Router router;
  router.add(http::verb::get, "/api/v1/health", Role::none,
             [](const Request&) { return Response::json(R"({"ok":true})"); });
  FakeAuth auth;
  Broadcaster b;
  ServerOptions o;
  o.port = 0;
  o.accept_retry = std::chrono::milliseconds(20);
  HttpServer server(o, router, auth, b);
  server.start();

  rlimit old{};
  ASSERT_EQ(getrlimit(RLIMIT_NOFILE, &old), 0);
  rlimit low = old;
  low.rlim_cur = static_cast<rlim_t>(open_descriptors()) + 32;
  ASSERT_EQ(setrlimit(RLIMIT_NOFILE, &low), 0);
  const int client = ::socket(AF_INET, SOCK_STREAM, 0);
  std::vector<int> filler;  // every free descriptor, so that the server's accept() fails
  for (int fd = 0; (fd = ::open("/dev/null", O_RDONLY)) >= 0;) filler.push_back(fd);
  ASSERT_GE(client, 0);
  std::unique_ptr<RawConnection> conn;
  try {
    conn = std::make_unique<RawConnection>(server.port(), client);  // completes in the kernel
  } catch (const std::exception& e) {
    ADD_FAILURE() << e.what();
  }
  const std::string line = "cannot accept connections";
  for (int i = 0; i < 1000 && log.count(line) == 0; ++i) {
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  for (const int fd : filler) ::close(fd);
  ASSERT_EQ(setrlimit(RLIMIT_NOFILE, &old), 0);
  EXPECT_EQ(log.count(line), 1u) << log.text();
  ASSERT_TRUE(conn);
  conn->send("GET /api/v1/health HTTP/1.1\r\nHost: 127.0.0.1\r\n\r\n");
  EXPECT_EQ(raw_status(conn->receive()), 200u);
  EXPECT_EQ(log.count(line), 1u);
  EXPECT_EQ(log.count("accepting connections again"), 1u) << log.text();
}

}  // namespace
}  // namespace jointrig::web
