// Every /api/v1 route over real HTTP on loopback against a fake lab, with its error paths, and
// the OpenAPI document checked against the router's routes.

#include "web/api_routes.hpp"

#include <gtest/gtest.h>

#include <boost/json.hpp>
#include <cmath>
#include <set>

#include "tests/support/http_client.hpp"
#include "web/api_error.hpp"
#include "web/json_text.hpp"
#include "web/sample_stream.hpp"
#include "web/server.hpp"

namespace jointrig::web {
namespace {

namespace json = boost::json;

// A small in-memory lab with the state rules the real one has, enough to exercise every path.
class FakeLab : public LabApi {
 public:
  struct Exp {
    std::string status;
    json::value plan;
  };
  std::map<std::int64_t, Exp> exps;
  std::int64_t next = 1;
  bool paused = false;
  bool tripped = false;
  std::vector<std::string> log;

  Exp& find(std::int64_t id) {
    const auto it = exps.find(id);
    if (it == exps.end()) throw ApiError::not_found("no experiment " + std::to_string(id));
    return it->second;
  }
  json::value health() override { return {{"status", "ok"}, {"tripped", tripped}}; }
  json::value rig() override { return {{"profile", "default"}}; }
  json::value submit(const json::value& plan, const std::string& who) override {
    if (!plan.is_object() || !plan.as_object().contains("type")) {
      throw ApiError::bad_request("type is required", "type");
    }
    log.push_back("submit by " + who);
    exps[next] = {"queued", plan};
    return {{"id", next++}, {"status", "queued"}};
  }
  json::value list(const ListQuery& q) override {
    json::array a;
    for (const auto& [id, e] : exps) {
      if (q.status && e.status != *q.status) continue;
      a.push_back(json::object{{"id", id}, {"status", e.status}});
    }
    return {{"items", a}, {"limit", q.limit}, {"offset", q.offset}};
  }
  json::value get(std::int64_t id) override { return {{"id", id}, {"status", find(id).status}}; }
  json::value cancel(std::int64_t id, const std::string&) override {
    Exp& e = find(id);
    if (e.status != "queued") throw ApiError::conflict("experiment is " + e.status);
    e.status = "cancelled";
    return get(id);
  }
  json::value abort(std::int64_t id, const std::string&) override {
    Exp& e = find(id);
    if (e.status != "running") throw ApiError::conflict("experiment is " + e.status);
    e.status = "cancelled";
    return get(id);
  }
  json::value rerun(std::int64_t id, const std::string& who) override {
    return submit(find(id).plan, who);
  }
  json::value queue() override { return {{"paused", paused}}; }
  json::value pause(const std::string&) override {
    paused = true;
    return queue();
  }
  json::value resume(const std::string&) override {
    paused = false;
    return queue();
  }
  json::value move(std::int64_t id, std::size_t position, const std::string&) override {
    if (find(id).status != "queued") throw ApiError::conflict("only queued experiments move");
    return {{"id", id}, {"position", position}};
  }
  SampleSet samples(std::int64_t id, const SampleQuery& q) override {
    find(id);
    SampleSet s;
    s.period_s = 0.5;
    s.decimate = q.decimate;
    s.channels = {"tau_s_Nm", "omega_l_rad_s"};
    s.columns = {{1.0, 2.0, 3.0}, {-1.0, 0.0, 1.5}};
    for (const auto& c : q.channels) {
      if (c != "tau_s_Nm" && c != "omega_l_rad_s") {
        throw ApiError::bad_request("unknown channel " + c, "channels");
      }
    }
    return s;
  }
  // One row a read: every block boundary of a streamed download is crossed.
  std::unique_ptr<SampleSource> open_samples(std::int64_t id, const SampleQuery& q) override {
    SampleSet s = samples(id, q);
    if (odd_shape) {
      s.columns[0][1] = std::nan("");
      s.first_index = 7;
    }
    return std::make_unique<MemorySampleSource>(std::move(s), 1);
  }
  bool odd_shape = false;  // a NaN and a first index that is not 0
  json::value metrics(std::int64_t id) override { return {{"id", id}, {"rise_time_s", 0.01}}; }
  json::value frf(std::int64_t id) override {
    if (find(id).plan.as_object().at("type").as_string() != "frf") {
      throw ApiError::conflict("experiment has no frequency response");
    }
    return {{"id", id}};
  }
  json::value analysis(const std::string& kind, const json::object& p) override {
    if (kind != "bode") throw ApiError::not_found("no analysis " + kind);
    if (!p.contains("controller"))
      throw ApiError::bad_request("controller is required", "controller");
    return {{"kind", kind}};
  }
  json::value plan_schema() override { return {{"type", "object"}}; }
  json::value estop(const std::string& who) override {
    tripped = true;
    log.push_back("estop by " + who);
    return health();
  }
  json::value reset(const std::string&) override {
    if (!tripped) throw ApiError::conflict("not tripped");
    tripped = false;
    return health();
  }
  json::value tokens() override {
    return {{"tokens", json::array{{{"name", "old"},
                                    {"role", "admin"},
                                    {"created_at", "2026-01-01T00:00:00Z"},
                                    {"revoked_at", nullptr}}}}};
  }
  json::value create_token(const std::string& name, const std::string& role) override {
    if (name == "taken") throw ApiError::conflict("token name taken");
    return {{"name", name}, {"role", role}, {"token", "secret"}};
  }
  json::value revoke_token(const std::string& name) override {
    if (name != "old") throw ApiError::not_found("no token " + name);
    return {{"revoked", name}};
  }
};

class Tokens : public Authenticator {
 public:
  [[nodiscard]] AuthMode mode() const override { return AuthMode::tokens; }
  [[nodiscard]] std::optional<Identity> verify(const std::string& t) const override {
    if (t == "view") return Identity{Role::viewer, "ann"};
    if (t == "op") return Identity{Role::operator_, "bob"};
    if (t == "adm") return Identity{Role::admin, "cy"};
    return std::nullopt;
  }
};

class ApiTest : public ::testing::Test {
 protected:
  void SetUp() override {
    add_api_routes(router_, lab_);
    ServerOptions o;
    o.port = 0;
    o.body_limit_bytes = 4096;
    server_ = std::make_unique<HttpServer>(o, router_, tokens_, broadcaster_);
    server_->start();
  }
  void TearDown() override { server_->stop(); }

  test::HttpResult call(const std::string& method, const std::string& target,
                        const std::string& token, const std::string& body = {}) {
    std::map<std::string, std::string> h;
    if (!token.empty()) h["Authorization"] = "Bearer " + token;
    return test::http_request(server_->port(), method, target, body, h);
  }
  static void expect_error(const test::HttpResult& r, unsigned status,
                           const std::string& field = {}) {
    EXPECT_EQ(r.status, status) << r.body;
    const auto v = json::parse(r.body);
    const auto& e = v.at("error").as_object();
    EXPECT_FALSE(e.at("code").as_string().empty());
    EXPECT_FALSE(e.at("message").as_string().empty());
    if (field.empty()) {
      EXPECT_TRUE(e.at("field").is_null()) << r.body;
    } else {
      EXPECT_EQ(e.at("field").as_string(), field) << r.body;
    }
  }

  FakeLab lab_;
  Tokens tokens_;
  Router router_;
  Broadcaster broadcaster_;
  std::unique_ptr<HttpServer> server_;
};

TEST_F(ApiTest, ExperimentLifecycleAndErrors) {
  auto r = call("POST", "/api/v1/experiments", "op", R"({"type":"step"})");
  ASSERT_EQ(r.status, 201u) << r.body;
  EXPECT_EQ(json::parse(r.body).at("id").as_int64(), 1);
  EXPECT_EQ(lab_.log.back(), "submit by bob");
  expect_error(call("POST", "/api/v1/experiments", "op", R"({"no_type":1})"), 400, "type");
  expect_error(call("POST", "/api/v1/experiments", "op", "{not json"), 400, "body");
  expect_error(call("POST", "/api/v1/experiments", "op"), 400, "body");
  expect_error(call("POST", "/api/v1/experiments", "view", R"({"type":"step"})"), 403);
  expect_error(call("POST", "/api/v1/experiments", "", R"({"type":"step"})"), 401);
  expect_error(call("POST", "/api/v1/experiments", "op", std::string(5000, ' ')), 413);

  EXPECT_EQ(call("GET", "/api/v1/experiments/1", "view").status, 200u);
  expect_error(call("GET", "/api/v1/experiments/99", "view"), 404);
  expect_error(call("GET", "/api/v1/experiments/abc", "view"), 400, "id");
  expect_error(call("GET", "/api/v1/experiments/0", "view"), 400, "id");

  r = call("GET", "/api/v1/experiments?status=queued&limit=10", "view");
  EXPECT_EQ(json::parse(r.body).at("items").as_array().size(), 1u);
  expect_error(call("GET", "/api/v1/experiments?limit=0", "view"), 400, "limit");
  expect_error(call("GET", "/api/v1/experiments?offset=-1", "view"), 400, "offset");

  EXPECT_EQ(call("POST", "/api/v1/experiments/1/rerun", "op").status, 201u);
  EXPECT_EQ(call("POST", "/api/v1/experiments/1/cancel", "op").status, 200u);
  expect_error(call("POST", "/api/v1/experiments/1/cancel", "op"), 409);
  expect_error(call("POST", "/api/v1/experiments/2/abort", "op"), 409);
  expect_error(call("POST", "/api/v1/experiments/7/abort", "op"), 404);
  expect_error(call("POST", "/api/v1/experiments/2/cancel", "view"), 403);
}

// The streamed download is byte for byte what the whole-run formatting gives: block boundaries,
// a NaN (null in JSON), a repeated channel and a query without channels included.
TEST_F(ApiTest, StreamedSamplesAreByteIdenticalToTheWholeRunText) {
  call("POST", "/api/v1/experiments", "op", R"({"type":"step"})");
  lab_.odd_shape = true;
  for (const std::string channels :
       {"", "&channels=tau_s_Nm", "&channels=omega_l_rad_s,tau_s_Nm,omega_l_rad_s"}) {
    const SampleQuery q;
    const auto whole = [&] {
      SampleSet s = lab_.samples(1, q);
      s.columns[0][1] = std::nan("");
      s.first_index = 7;
      return s;
    }();
    const SampleSet& picked = whole;  // the fake ignores the channel selection
    auto r = call("GET", "/api/v1/experiments/1/samples?format=csv" + channels, "view");
    ASSERT_EQ(r.status, 200u) << r.body;
    EXPECT_EQ(r.headers.at("Transfer-Encoding"), "chunked");
    EXPECT_EQ(r.body, samples_csv(picked)) << channels;
    r = call("GET", "/api/v1/experiments/1/samples?format=json" + channels, "view");
    ASSERT_EQ(r.status, 200u) << r.body;
    EXPECT_EQ(r.body, json_text(samples_json(picked))) << channels;
    EXPECT_NE(r.body.find("null"), std::string::npos);
  }
  // No rows at all: the empty arrays.
  SampleSet none;
  none.period_s = 0.5;
  none.channels = {"a", "b"};
  none.columns = {{}, {}};
  auto source = std::make_unique<MemorySampleSource>(none, 1);
  JsonSampleStream json_stream(std::move(source));
  std::string text;
  while (json_stream.next(text)) {
  }
  EXPECT_EQ(text, json_text(samples_json(none)));
  CsvSampleStream csv_stream(std::make_unique<MemorySampleSource>(none, 1));
  text.clear();
  while (csv_stream.next(text)) {
  }
  EXPECT_EQ(text, samples_csv(none));
}

TEST_F(ApiTest, SamplesAsJsonAndCsvWithValidation) {
  call("POST", "/api/v1/experiments", "op", R"({"type":"step"})");
  auto r = call("GET", "/api/v1/experiments/1/samples?channels=tau_s_Nm", "view");
  ASSERT_EQ(r.status, 200u);
  const auto v = json::parse(r.body);
  EXPECT_DOUBLE_EQ(v.at("t_s").as_array().at(2).as_double(), 1.0);
  r = call("GET", "/api/v1/experiments/1/samples?format=csv", "view");
  EXPECT_EQ(r.headers.at("Content-Type"), "text/csv; charset=utf-8");
  EXPECT_EQ(r.body.substr(0, r.body.find('\n')), "t_s,tau_s_Nm,omega_l_rad_s");
  expect_error(call("GET", "/api/v1/experiments/1/samples?format=xml", "view"), 400, "format");
  expect_error(call("GET", "/api/v1/experiments/1/samples?decimate=0", "view"), 400, "decimate");
  expect_error(call("GET", "/api/v1/experiments/1/samples?t0_s=2&t1_s=1", "view"), 400, "t1_s");
  expect_error(call("GET", "/api/v1/experiments/1/samples?t0_s=-1", "view"), 400, "t0_s");
  // Far beyond any run: it must not overflow the conversion to a sample index.
  expect_error(call("GET", "/api/v1/experiments/1/samples?t0_s=1e300", "view"), 400, "t0_s");
  expect_error(call("GET", "/api/v1/experiments/1/samples?channels=bogus", "view"), 400,
               "channels");
  expect_error(call("GET", "/api/v1/experiments/5/samples", "view"), 404);
  EXPECT_EQ(call("GET", "/api/v1/experiments/1/metrics", "view").status, 200u);
  expect_error(call("GET", "/api/v1/experiments/1/frf", "view"), 409);
}

TEST_F(ApiTest, QueueRigAnalysisAndSafety) {
  call("POST", "/api/v1/experiments", "op", R"({"type":"frf"})");
  EXPECT_EQ(call("GET", "/api/v1/experiments/1/frf", "view").status, 200u);
  EXPECT_EQ(call("POST", "/api/v1/queue/pause", "op").status, 200u);
  EXPECT_TRUE(lab_.paused);
  EXPECT_EQ(call("POST", "/api/v1/queue/resume", "op").status, 200u);
  EXPECT_EQ(call("GET", "/api/v1/queue", "view").status, 200u);
  EXPECT_EQ(call("POST", "/api/v1/queue/move", "op", R"({"id":1,"position":0})").status, 200u);
  expect_error(call("POST", "/api/v1/queue/move", "op", R"({"id":1})"), 400, "position");
  expect_error(call("POST", "/api/v1/queue/move", "op", R"({"id":"x","position":0})"), 400, "id");
  expect_error(call("POST", "/api/v1/queue/move", "op", R"({"id":9,"position":0})"), 404);
  expect_error(call("POST", "/api/v1/queue/pause", "view"), 403);

  EXPECT_EQ(call("GET", "/api/v1/rig", "view").status, 200u);
  expect_error(call("GET", "/api/v1/rig", ""), 401);
  EXPECT_EQ(call("GET", "/api/v1/health", "").status, 200u);
  EXPECT_EQ(call("GET", "/api/v1/plan-schema", "view").status, 200u);
  EXPECT_EQ(call("POST", "/api/v1/analysis/bode", "view", R"({"controller":"dob"})").status, 200u);
  expect_error(call("POST", "/api/v1/analysis/bode", "view", R"({})"), 400, "controller");
  expect_error(call("POST", "/api/v1/analysis/nonsense", "view", R"({})"), 404);

  // e-stop is open to every authenticated role; reset needs admin and a trip.
  EXPECT_EQ(call("POST", "/api/v1/estop", "view").status, 200u);
  EXPECT_EQ(lab_.log.back(), "estop by ann");
  expect_error(call("POST", "/api/v1/estop", ""), 401);
  expect_error(call("POST", "/api/v1/reset", "op"), 403);
  EXPECT_EQ(call("POST", "/api/v1/reset", "adm").status, 200u);
  expect_error(call("POST", "/api/v1/reset", "adm"), 409);
}

TEST_F(ApiTest, TokensNeedAdmin) {
  EXPECT_EQ(call("GET", "/api/v1/tokens", "adm").status, 200u);
  expect_error(call("GET", "/api/v1/tokens", "op"), 403);
  EXPECT_EQ(call("POST", "/api/v1/tokens", "adm", R"({"name":"n","role":"viewer"})").status, 201u);
  expect_error(call("POST", "/api/v1/tokens", "adm", R"({"name":"n","role":"king"})"), 400, "role");
  expect_error(call("POST", "/api/v1/tokens", "adm", R"({"role":"viewer"})"), 400, "name");
  expect_error(call("POST", "/api/v1/tokens", "adm", R"({"name":"taken","role":"viewer"})"), 409);
  EXPECT_EQ(call("DELETE", "/api/v1/tokens/old", "adm").status, 200u);
  expect_error(call("DELETE", "/api/v1/tokens/none", "adm"), 404);
}

// Query parameters are decoded by Boost.URL as a form is: %20 and '+' are spaces, %2C a comma
// inside a value; a parameter given twice, or with a broken escape, is a 400 naming it.
TEST_F(ApiTest, QueryParametersAreDecodedAndBadOnesNamed) {
  call("POST", "/api/v1/experiments", "op", R"({"type":"step"})");
  const auto message = [](const test::HttpResult& r) {
    return std::string(json::parse(r.body).at("error").at("message").as_string());
  };
  auto r = call("GET", "/api/v1/experiments/1/samples?channels=tau%20s", "view");
  expect_error(r, 400, "channels");
  EXPECT_EQ(message(r), "unknown channel tau s");
  r = call("GET", "/api/v1/experiments/1/samples?channels=tau+s", "view");
  EXPECT_EQ(message(r), "unknown channel tau s");
  r = call("GET", "/api/v1/experiments/1/samples?channels=tau_s_Nm%2Cwhat", "view");
  EXPECT_EQ(message(r), "unknown channel what");
  EXPECT_EQ(
      call("GET", "/api/v1/experiments/1/samples?channels=tau_s_Nm%2Comega_l_rad_s&t0_s=0", "view")
          .status,
      200u);
  EXPECT_EQ(call("GET", "/api/v1/experiments?st%61tus=queued&limit=1%30", "view").body,
            call("GET", "/api/v1/experiments?status=queued&limit=10", "view").body);

  r = call("GET", "/api/v1/experiments?limit=10&limit=20", "view");
  expect_error(r, 400, "limit");
  EXPECT_EQ(message(r), "query parameter 'limit' is given more than once");
  r = call("GET", "/api/v1/experiments?limit=%zz", "view");
  expect_error(r, 400, "limit");
  EXPECT_EQ(message(r), "query parameter 'limit' is not valid percent-encoding");
  expect_error(call("GET", "/api/v1/experiments?offset=0&limit=%2", "view"), 400, "limit");
  expect_error(call("GET", "/api/v1/experiments?l%69mit=%", "view"), 400, "limit");
  // The values are still checked as before.
  r = call("GET", "/api/v1/experiments?limit=1%3000", "view");  // "1000": the upper end
  EXPECT_EQ(r.status, 200u) << r.body;
  r = call("GET", "/api/v1/experiments?limit=1%2B1", "view");  // "1+1", not a number
  expect_error(r, 400, "limit");
  EXPECT_EQ(message(r), "limit must be an integer in 1..1000, got '1+1'");
  expect_error(call("GET", "/api/v1/experiments/1/samples?t0_s=%2D1", "view"), 400, "t0_s");
}

// Every route is documented with its method and role, and every documented operation exists
// (the WebSocket stream is served by the session, not the router).
TEST_F(ApiTest, OpenApiDocumentMatchesRoutes) {
  const auto r = call("GET", "/api/v1/openapi.json", "");
  ASSERT_EQ(r.status, 200u);
  const auto doc = json::parse(r.body);
  EXPECT_EQ(std::string(doc.at("openapi").as_string()).substr(0, 2), "3.");
  std::set<std::string> documented;
  for (const auto& [path, item] : doc.at("paths").as_object()) {
    for (const auto& [method, op] : item.as_object()) {
      documented.insert(std::string(method) + " " + std::string(path) + " " +
                        std::string(op.at("x-jointrig-role").as_string()));
    }
  }
  std::set<std::string> routed;
  for (const auto& route : router_.routes()) {
    std::string m(boost::beast::http::to_string(route.method));
    for (auto& c : m) c = static_cast<char>(std::tolower(c));
    routed.insert(m + " " + route.pattern + " " + role_name(route.min_role));
  }
  routed.insert("get /api/v1/stream viewer");
  EXPECT_EQ(documented, routed);
}

}  // namespace
}  // namespace jointrig::web
