// Every REST answer of a real jointrigd, held to web/openapi.json: each route is driven to each
// status it can answer (but abort's 200, which needs a run caught while running, and the
// WebSocket's 101), and every answer's status must be one the document declares for its
// operation, and its JSON body must validate against the schema the document gives for that
// status (daemon/plan/json_schema.hpp, in its OpenAPI 3.0 dialect).

#include <gtest/gtest.h>

#include <boost/json.hpp>
#include <chrono>
#include <set>
#include <thread>

#include "daemon/access/token_store.hpp"
#include "daemon/plan/json_schema.hpp"
#include "db/store.hpp"
#include "tests/support/daemon_fixture.hpp"
#include "tests/support/files.hpp"
#include "tests/support/http_client.hpp"
#include "tests/support/temp_dir.hpp"

namespace jointrig {
namespace {

namespace json = boost::json;
using test::HttpResult;

// "/api/v1/experiments/{id}" as a JSON pointer token.
std::string pointer_token(const std::string& s) {
  std::string out;
  for (const char c : s) {
    if (c == '~') {
      out += "~0";
    } else if (c == '/') {
      out += "~1";
    } else {
      out += c;
    }
  }
  return out;
}

class OpenApiConformance : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    // --auth none: every caller is admin, so each answer is the route's, not a 401; the
    // tokens exist for the routes that list or revoke them.
    daemon_ = new test::DaemonWithTokens({"viewer", "operator", "admin"},
                                         {"--auth", "none", "--pace", "fast"});
    viewer_ = &daemon_->token("viewer");
    operator_ = &daemon_->token("operator");
    admin_ = &daemon_->token("admin");
  }
  static void TearDownTestSuite() { delete daemon_; }

  void SetUp() override {
    const HttpResult r = test::http_request(daemon_->port(), "GET", "/api/v1/openapi.json");
    ASSERT_EQ(r.status, 200u);
    doc_ = json::parse(r.body);
  }

  // Sends the request and holds its answer to the document's `method` `pattern` operation.
  json::value check(const std::string& method, const std::string& pattern,
                    const std::string& target, const std::string& token,
                    const std::string& body = {}) {
    std::map<std::string, std::string> h;
    if (!token.empty()) h["Authorization"] = "Bearer " + token;
    const HttpResult r = test::http_request(daemon_->port(), method, target, body, h);
    std::string m = method;
    for (auto& c : m) c = static_cast<char>(std::tolower(c));
    const std::string status = std::to_string(r.status);
    answered_.insert(m + " " + pattern + " " + status);
    SCOPED_TRACE(method + " " + target + " -> " + status + ": " + r.body.substr(0, 400));
    const std::string op = "#/paths/" + pointer_token(pattern) + "/" + m;
    std::error_code ec;
    const json::value* responses = doc_.find_pointer(op.substr(1) + "/responses", ec);
    if (responses == nullptr) {
      ADD_FAILURE() << "the document has no operation " << op;
      return nullptr;
    }
    std::string where = op + "/responses/" + status;
    const json::value* response = responses->as_object().if_contains(status);
    if (response == nullptr) {
      ADD_FAILURE() << "status " << status << " is not declared for " << m << " " << pattern;
      return nullptr;
    }
    if (const auto* ref = response->as_object().if_contains("$ref")) {
      where = std::string(ref->as_string());
      response = doc_.find_pointer(where.substr(1), ec);
      if (response == nullptr) {
        ADD_FAILURE() << "dangling " << where;
        return nullptr;
      }
    }
    const json::value* content = response->as_object().if_contains("content");
    const bool is_json = r.headers.count("Content-Type") != 0
                             ? r.headers.at("Content-Type").rfind("application/json", 0) == 0
                             : true;
    if (!is_json) {
      const std::string type = r.headers.at("Content-Type");
      const std::string media = type.substr(0, type.find(';'));
      EXPECT_TRUE(content != nullptr && content->as_object().contains(media))
          << media << " is not declared";
      return nullptr;
    }
    if (content == nullptr || !content->as_object().contains("application/json")) {
      ADD_FAILURE() << "a JSON body where the document declares none (" << where << ")";
      return nullptr;
    }
    boost::system::error_code jec;
    json::value v = json::parse(r.body, jec);
    if (jec) {
      ADD_FAILURE() << "not JSON";
      return nullptr;
    }
    try {
      const JsonSchema schema(doc_, where + "/content/application~1json/schema");
      schema.validate(v);
    } catch (const SchemaError& e) {
      ADD_FAILURE() << "the body does not match " << where << ": " << e.what();
    }
    return v;
  }

  // Submits `plan` and waits until it has left the queue; its id.
  std::int64_t run_to_end(const std::string& plan) {
    const json::value s =
        check("POST", "/api/v1/experiments", "/api/v1/experiments", *operator_, plan);
    if (!s.is_object()) return 0;
    const std::int64_t id = s.at("id").as_int64();
    const std::string target = "/api/v1/experiments/" + std::to_string(id);
    std::map<std::string, std::string> h{{"Authorization", "Bearer " + *viewer_}};
    for (int i = 0; i < 2400; ++i) {
      const HttpResult r = test::http_request(daemon_->port(), "GET", target, {}, h);
      const std::string status(json::parse(r.body).at("status").as_string());
      if (status != "queued" && status != "running") break;
      std::this_thread::sleep_for(std::chrono::milliseconds(50));
    }
    return id;
  }

  static test::DaemonWithTokens* daemon_;
  static const std::string* viewer_;
  static const std::string* operator_;
  static const std::string* admin_;
  json::value doc_;
  std::set<std::string> answered_;
};

test::DaemonWithTokens* OpenApiConformance::daemon_ = nullptr;
const std::string* OpenApiConformance::viewer_ = nullptr;
const std::string* OpenApiConformance::operator_ = nullptr;
const std::string* OpenApiConformance::admin_ = nullptr;

std::string plan_file(const std::string& name) {
  return test::read_file(std::string(JOINTRIG_SOURCE_DIR_PATH) + "/rigs/plans/" + name);
}

TEST_F(OpenApiConformance, EveryAnswerIsDeclaredAndMatchesItsSchema) {
  const std::string v = *viewer_;
  const std::string op = *operator_;
  const std::string adm = *admin_;
  // Public, and the viewer's reads.
  check("GET", "/api/v1/health", "/api/v1/health", "");
  check("GET", "/api/v1/health", "/api/v1/health?x=%zz", "");
  check("GET", "/api/v1/openapi.json", "/api/v1/openapi.json", "");
  check("GET", "/api/v1/rig", "/api/v1/rig", v);
  check("GET", "/api/v1/rig", "/api/v1/rig", "");
  check("GET", "/api/v1/rig", "/api/v1/rig", "jtr_0");
  check("GET", "/api/v1/plan-schema", "/api/v1/plan-schema", v);
  check("GET", "/api/v1/plans/examples", "/api/v1/plans/examples", v);
  check("GET", "/api/v1/plans/examples", "/api/v1/plans/examples", "");
  check("GET", "/api/v1/queue", "/api/v1/queue", v);

  // Runs to the end: a step (no frequency response) and a backdrive (one).
  const std::string step = std::to_string(run_to_end(plan_file("step.json")));
  const std::string back = std::to_string(run_to_end(plan_file("backdrive.json")));
  const std::string e = "/api/v1/experiments/";
  check("GET", "/api/v1/experiments", "/api/v1/experiments?status=completed&limit=5", v);
  check("GET", "/api/v1/experiments", "/api/v1/experiments?limit=0", v);
  check("POST", "/api/v1/experiments", "/api/v1/experiments", op, R"({"type":"spin"})");
  check("POST", "/api/v1/experiments", "/api/v1/experiments", v, plan_file("step.json"));
  check("GET", "/api/v1/experiments/{id}", e + step, v);
  check("GET", "/api/v1/experiments/{id}", e + back, v);
  check("GET", "/api/v1/experiments/{id}", e + "999", v);
  check("GET", "/api/v1/experiments/{id}", e + "abc", v);
  check("GET", "/api/v1/experiments/{id}/samples", e + step + "/samples?decimate=100", v);
  check("GET", "/api/v1/experiments/{id}/samples",
        e + step + "/samples?format=csv&channels=tau_s_Nm&decimate=100", v);
  check("GET", "/api/v1/experiments/{id}/samples", e + step + "/samples?decimate=0", v);
  check("GET", "/api/v1/experiments/{id}/samples", e + "999/samples", v);
  check("GET", "/api/v1/experiments/{id}/metrics", e + step + "/metrics", v);
  check("GET", "/api/v1/experiments/{id}/metrics", e + back + "/metrics", v);
  check("GET", "/api/v1/experiments/{id}/metrics", e + "999/metrics", v);
  check("GET", "/api/v1/experiments/{id}/frf", e + back + "/frf", v);
  check("GET", "/api/v1/experiments/{id}/frf", e + step + "/frf", v);
  check("GET", "/api/v1/experiments/{id}/frf", e + "999/frf", v);
  check("POST", "/api/v1/experiments/{id}/cancel", e + step + "/cancel", op);
  check("POST", "/api/v1/experiments/{id}/cancel", e + "999/cancel", op);
  check("POST", "/api/v1/experiments/{id}/abort", e + step + "/abort", op);
  check("POST", "/api/v1/experiments/{id}/abort", e + "999/abort", op);
  check("POST", "/api/v1/experiments/{id}/rerun", e + "999/rerun", op);

  // The queue, paused so that what is queued stays queued.
  check("POST", "/api/v1/queue/pause", "/api/v1/queue/pause", op);
  const json::value a = check("POST", "/api/v1/experiments/{id}/rerun", e + step + "/rerun", op);
  const json::value b =
      check("POST", "/api/v1/experiments", "/api/v1/experiments", op, plan_file("step.json"));
  ASSERT_TRUE(a.is_object() && b.is_object());
  const std::string ida = std::to_string(a.at("id").as_int64());
  const std::string idb = std::to_string(b.at("id").as_int64());
  check("GET", "/api/v1/queue", "/api/v1/queue", v);
  check("GET", "/api/v1/experiments/{id}", e + ida, v);
  check("GET", "/api/v1/experiments/{id}/metrics", e + ida + "/metrics", v);
  check("GET", "/api/v1/experiments/{id}/frf", e + ida + "/frf", v);
  check("GET", "/api/v1/experiments/{id}/samples", e + ida + "/samples", v);
  check("POST", "/api/v1/queue/move", "/api/v1/queue/move", op,
        R"({"id":)" + idb + R"(,"position":0})");
  check("POST", "/api/v1/queue/move", "/api/v1/queue/move", op, R"({"id":999,"position":0})");
  check("POST", "/api/v1/queue/move", "/api/v1/queue/move", op,
        R"({"id":)" + step + R"(,"position":0})");
  check("POST", "/api/v1/queue/move", "/api/v1/queue/move", op, R"({"id":"x","position":0})");
  check("POST", "/api/v1/experiments/{id}/cancel", e + ida + "/cancel", op);
  check("POST", "/api/v1/experiments/{id}/abort", e + idb + "/abort", op);
  check("POST", "/api/v1/experiments/{id}/cancel", e + idb + "/cancel", op);
  check("POST", "/api/v1/queue/resume", "/api/v1/queue/resume", op);

  // Analysis: every kind, a bad request, an unknown kind.
  for (const std::string kind : {"design", "bode", "margins", "poles", "drivability", "robustness",
                                 "ke-boundary", "response"}) {
    check("POST", "/api/v1/analysis/{kind}", "/api/v1/analysis/" + kind, v,
          kind == "design" || kind == "ke-boundary" ? R"({"controller":"rrc_ltc"})"
                                                    : R"({"controller":"rrc_ltc","points":20})");
  }
  check("POST", "/api/v1/analysis/{kind}", "/api/v1/analysis/bode", v,
        R"({"controller":"dob","points":1})");
  check("POST", "/api/v1/analysis/{kind}", "/api/v1/analysis/nyquist", v,
        R"({"controller":"dob"})");

  // Tokens.
  check("GET", "/api/v1/tokens", "/api/v1/tokens", adm);
  check("GET", "/api/v1/tokens", "/api/v1/tokens", op);
  check("POST", "/api/v1/tokens", "/api/v1/tokens", adm, R"({"name":"ci","role":"viewer"})");
  check("POST", "/api/v1/tokens", "/api/v1/tokens", adm, R"({"name":"ci","role":"viewer"})");
  check("POST", "/api/v1/tokens", "/api/v1/tokens", adm, R"({"name":"ci","role":"king"})");
  check("POST", "/api/v1/tokens", "/api/v1/tokens", adm, R"({"name":"a b","role":"viewer"})");
  check("DELETE", "/api/v1/tokens/{name}", "/api/v1/tokens/ci", adm);
  check("DELETE", "/api/v1/tokens/{name}", "/api/v1/tokens/ci", adm);
  check("GET", "/api/v1/tokens", "/api/v1/tokens", adm);

  // Joints, calibrations, recipes and acceptance (issue 14).
  const std::string j = "/api/v1/joints";
  const std::string one = "/api/v1/joints/{serial}";
  const std::string cals = "/api/v1/joints/{serial}/calibrations";
  const std::string hist = "/api/v1/joints/{serial}/history";
  const std::string cal =
      R"({"sensor_serial":"TS-1","calibrated_on":"2026-01-01","due_on":"2099-01-01",)"
      R"("scale":1.0,"offset_Nm":0.0})";
  check("GET", j, j, v);
  check("POST", j, j, op, R"({"serial":"C-1","variant":"default"})");
  check("POST", j, j, op, R"({"serial":"C-2","variant":"default"})");
  check("POST", j, j, op, R"({"serial":"C-1","variant":"default"})");
  check("POST", j, j, op, R"({"serial":"C 1","variant":"default"})");
  check("GET", j, j, v);
  check("GET", one, j + "/C-1", v);
  check("GET", one, j + "/C-9", v);
  check("PATCH", one, j + "/C-1", op, R"({"firmware_version":"2.0"})");
  check("PATCH", one, j + "/C-1", op, R"({"colour":"red"})");
  check("PATCH", one, j + "/C-9", op, R"({"variant":"x"})");
  check("POST", cals, j + "/C-1/calibrations", op, cal);
  check("POST", cals, j + "/C-1/calibrations", op, R"({"sensor_serial":"TS-1"})");
  check("POST", cals, j + "/C-9/calibrations", op, cal);
  check("GET", cals, j + "/C-1/calibrations", v);
  check("GET", cals, j + "/C-9/calibrations", v);
  check("GET", one, j + "/C-1", v);
  check("GET", "/api/v1/recipes", "/api/v1/recipes", v);
  const std::string acc = "/api/v1/acceptance";
  const json::value queued = check("POST", acc, acc, op, R"({"serial":"C-1","recipe":"default"})");
  check("POST", acc, acc, op, R"({"serial":"C-9","recipe":"default"})");
  check("POST", acc, acc, op, R"({"serial":"C-1"})");
  check("POST", acc, acc, op, R"({"serial":"C-2","recipe":"default"})");  // no calibration
  ASSERT_TRUE(queued.is_object());
  const std::string aid = std::to_string(queued.at("id").as_int64());
  const std::string one_acc = acc + "/" + aid;
  check("GET", acc + "/{id}", one_acc, v);  // queued or running
  for (int i = 0; i < 1200; ++i) {
    const HttpResult r = test::http_request(daemon_->port(), "GET", one_acc);
    const std::string state(json::parse(r.body).at("state").as_string());
    if (state != "queued" && state != "running") break;
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
  }
  check("GET", acc, acc, v);
  check("GET", acc, acc + "?serial=C-1", v);
  check("GET", acc, acc + "?serial=C-9", v);
  check("GET", acc + "/{id}", acc + "/" + aid, v);
  check("GET", acc + "/{id}", acc + "/999", v);
  check("GET", acc + "/{id}", acc + "/abc", v);
  check("GET", acc + "/{id}/report", acc + "/" + aid + "/report", v);
  check("GET", acc + "/{id}/report", acc + "/999/report", v);
  check("GET", acc + "/{id}/certificate", acc + "/" + aid + "/certificate", v);
  check("GET", acc + "/{id}/certificate", acc + "/999/certificate", v);
  check("GET", one, j + "/C-1", v);  // with its last acceptance
  check("GET", hist, j + "/C-1/history", v);
  check("GET", hist, j + "/C-1/history?golden=C-1", v);
  check("GET", hist, j + "/C-1/history?golden=C-9", v);
  check("GET", hist, j + "/C-1/history?golden=C-2", v);
  check("GET", hist, j + "/C-1/history?golden=,", v);
  check("GET", hist, j + "/C-9/history", v);
  // One that waits in a paused queue has no report yet: its certificate is 409.
  check("POST", "/api/v1/queue/pause", "/api/v1/queue/pause", op);
  const json::value waiting = check("POST", acc, acc, op, R"({"serial":"C-1","recipe":"default"})");
  ASSERT_TRUE(waiting.is_object());
  const std::string wid = std::to_string(waiting.at("id").as_int64());
  check("GET", acc + "/{id}/certificate", acc + "/" + wid + "/certificate", v);
  check("GET", acc + "/{id}/report", acc + "/" + wid + "/report", v);
  check("POST", "/api/v1/experiments/{id}/cancel",
        e + std::to_string(waiting.at("experiment_id").as_int64()) + "/cancel", op);
  check("GET", acc + "/{id}", acc + "/" + wid, v);
  check("POST", "/api/v1/queue/resume", "/api/v1/queue/resume", op);
  check("DELETE", one, j + "/C-1", adm);  // has acceptance runs: 409
  check("DELETE", one, j + "/C-2", adm);
  check("DELETE", one, j + "/C-9", adm);
  // The rig check: 400 for options out of bounds, 409 on this simulated rig (200:
  // tests/daemon/rig_check_daemon_test.cpp, on the emulated CAN rig).
  check("POST", "/api/v1/rig/check", "/api/v1/rig/check", op, R"({"pulse_fraction":0.5})");
  check("POST", "/api/v1/rig/check", "/api/v1/rig/check", op, "{}");

  // E-stop and reset, last (an e-stop pauses the queue).
  check("POST", "/api/v1/reset", "/api/v1/reset", adm);
  check("POST", "/api/v1/estop", "/api/v1/estop", v);
  check("GET", "/api/v1/health", "/api/v1/health", "");
  check("GET", "/api/v1/rig", "/api/v1/rig", v);
  check("POST", "/api/v1/reset", "/api/v1/reset", op);
  check("POST", "/api/v1/reset", "/api/v1/reset", adm);

  // What was answered, for the record of a failure.
  std::string all;
  for (const auto& s : answered_) all += s + "\n";
  SCOPED_TRACE(all);
  // Every documented operation was driven (the stream is the WebSocket's).
  for (const auto& [path, item] : doc_.at("paths").as_object()) {
    for (const auto& [method, o] : item.as_object()) {
      if (path == "/api/v1/stream") continue;
      const std::string prefix = std::string(method) + " " + std::string(path) + " ";
      const bool driven = std::any_of(answered_.begin(), answered_.end(),
                                      [&](const auto& s) { return s.rfind(prefix, 0) == 0; });
      EXPECT_TRUE(driven) << prefix;
    }
  }
}

// The check can fail: an answer of a shape the document does not declare is caught.
TEST(OpenApiSchema, ABareArrayIsNotTheTokenList) {
  const json::value doc =
      json::parse(test::read_file(std::string(JOINTRIG_SOURCE_DIR_PATH) + "/web/openapi.json"));
  const JsonSchema schema(
      doc, "#/paths/~1api~1v1~1tokens/get/responses/200/content/application~1json/schema");
  EXPECT_THROW(schema.validate(json::parse(R"([{"name":"a","role":"admin"}])")), SchemaError);
  EXPECT_NO_THROW(schema.validate(json::parse(
      R"({"tokens":[{"name":"a","role":"admin","created_at":"2026-01-01T00:00:00Z",
                     "revoked_at":null}]})")));
}

}  // namespace
}  // namespace jointrig
