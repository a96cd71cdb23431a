#include "web/server.hpp"

#include <gtest/gtest.h>

#include <boost/json.hpp>
#include <filesystem>
#include <fstream>
#include <thread>

#include "rt_core/field_error.hpp"
#include "tests/support/http_client.hpp"
#include "web/api_error.hpp"
#include "web/static_files.hpp"

namespace jointrig::web {
namespace {

namespace http = boost::beast::http;

class FakeAuth : public Authenticator {
 public:
  bool configured = true;
  [[nodiscard]] bool tokens_configured() const override { return configured; }
  [[nodiscard]] std::optional<Identity> verify(const std::string& t) const override {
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
    router_.add(http::verb::post, "/api/v1/things", Role::operator_, [](const Request& r) {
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
    server_ = std::make_unique<HttpServer>(o, router_, auth_, broadcaster_);
    server_->start();
  }
  void TearDown() override {
    server_->stop();
    std::filesystem::remove_all(dir_);
  }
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

TEST(ServerBind, RefusesNonLoopbackWithoutTokens) {
  Router router;
  struct NoTokens : Authenticator {
    [[nodiscard]] bool tokens_configured() const override { return false; }
    [[nodiscard]] std::optional<Identity> verify(const std::string&) const override {
      return std::nullopt;
    }
  } auth;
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

}  // namespace
}  // namespace jointrig::web
