// Joints and their acceptance over the REST API of a real jointrigd (issue 14): the roles, the
// error paths (each naming its field), a battery queued and run to its end on the daemon's loop
// (its stored report valid against the report schema and the same as its NDJSON download, and
// its experiment; the certificate from the stored records), the history with a golden spread,
// and the durability of the report: an abort halfway ends ERROR with the finished measurements,
// kill -9 halfway leaves it `interrupted` with its partial report.

#include <gtest/gtest.h>

#include <boost/json.hpp>
#include <chrono>
#include <cmath>
#include <set>
#include <thread>

#include "daemon/acceptance/report.hpp"
#include "db/store.hpp"
#include "rt_core/core/field_error.hpp"
#include "tests/support/daemon_fixture.hpp"
#include "tests/support/http_client.hpp"

namespace jointrig {
namespace {

namespace json = boost::json;
using test::HttpResult;

constexpr const char* kCalibration =
    R"({"sensor_serial":"TS-7","calibrated_on":"2026-01-10","due_on":"2099-01-10","scale":1.0,"offset_Nm":0.0})";

std::string field_of(const HttpResult& r) {
  const json::value v = json::parse(r.body);
  const auto& f = v.at("error").at("field");
  return f.is_string() ? std::string(f.as_string()) : "";
}

std::vector<json::object> records_of(const json::value& acceptance) {
  std::vector<json::object> out;
  for (const auto& r : acceptance.at("records").as_array()) out.push_back(r.as_object());
  return out;
}

// --- roles and error paths (one daemon for the suite, tokens per role) -------------------------

class AcceptanceApi : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    daemon_ = new test::DaemonWithTokens({"viewer", "operator", "admin"}, {"--pace", "fast"});
  }
  static void TearDownTestSuite() { delete daemon_; }
  static HttpResult as(const std::string& role, const std::string& method,
                       const std::string& target, const std::string& body = {}) {
    return daemon_->call(method, target, body, role.empty() ? "" : daemon_->token(role));
  }
  static void expect_error(const HttpResult& r, unsigned status, const std::string& field) {
    EXPECT_EQ(r.status, status) << r.body;
    if (r.status >= 400) {
      EXPECT_EQ(field_of(r), field) << r.body;
    }
  }
  // Polls the acceptance until it has left queued and running.
  static json::value wait_end(std::int64_t id, double timeout_s = 120.0) {
    const auto end = std::chrono::steady_clock::now() + std::chrono::duration<double>(timeout_s);
    json::value a;
    while (std::chrono::steady_clock::now() < end) {
      a = json::parse(as("viewer", "GET", "/api/v1/acceptance/" + std::to_string(id)).body);
      const auto state = a.at("state").as_string();
      if (state != "queued" && state != "running") return a;
      std::this_thread::sleep_for(std::chrono::milliseconds(100));
    }
    ADD_FAILURE() << "acceptance " << id << " did not end: " << a;
    return a;
  }
  static test::DaemonWithTokens* daemon_;
};

test::DaemonWithTokens* AcceptanceApi::daemon_ = nullptr;

TEST_F(AcceptanceApi, RolesViewerReadsOperatorWritesAdminDeletes) {
  const std::string joint = R"({"serial":"R-1","variant":"default"})";
  EXPECT_EQ(as("", "GET", "/api/v1/joints").status, 401u);
  EXPECT_EQ(as("viewer", "POST", "/api/v1/joints", joint).status, 403u);
  EXPECT_EQ(as("operator", "POST", "/api/v1/joints", joint).status, 201u);
  EXPECT_EQ(as("viewer", "GET", "/api/v1/joints/R-1").status, 200u);
  EXPECT_EQ(as("viewer", "PATCH", "/api/v1/joints/R-1", R"({"firmware_version":"2"})").status,
            403u);
  EXPECT_EQ(as("operator", "PATCH", "/api/v1/joints/R-1", R"({"firmware_version":"2"})").status,
            200u);
  EXPECT_EQ(as("viewer", "POST", "/api/v1/joints/R-1/calibrations", kCalibration).status, 403u);
  EXPECT_EQ(as("operator", "POST", "/api/v1/joints/R-1/calibrations", kCalibration).status, 201u);
  EXPECT_EQ(as("viewer", "GET", "/api/v1/joints/R-1/calibrations").status, 200u);
  EXPECT_EQ(as("viewer", "GET", "/api/v1/recipes").status, 200u);
  EXPECT_EQ(as("viewer", "GET", "/api/v1/acceptance").status, 200u);
  EXPECT_EQ(
      as("viewer", "POST", "/api/v1/acceptance", R"({"serial":"R-1","recipe":"default"})").status,
      403u);
  EXPECT_EQ(as("operator", "DELETE", "/api/v1/joints/R-1").status, 403u);
  const HttpResult del = as("admin", "DELETE", "/api/v1/joints/R-1");
  EXPECT_EQ(del.status, 200u) << del.body;
  EXPECT_EQ(as("viewer", "GET", "/api/v1/joints/R-1").status, 404u);
  EXPECT_EQ(as("viewer", "GET", "/api/v1/joints/R-1/calibrations").status, 404u);
}

TEST_F(AcceptanceApi, BadRequestsAreRefusedNamingTheField) {
  // Joints.
  expect_error(as("operator", "POST", "/api/v1/joints", R"({"variant":"default"})"), 400, "serial");
  expect_error(as("operator", "POST", "/api/v1/joints", R"({"serial":"a/b","variant":"x"})"), 400,
               "serial");
  expect_error(as("operator", "POST", "/api/v1/joints", R"({"serial":"E-1"})"), 400, "variant");
  expect_error(as("operator", "POST", "/api/v1/joints", R"({"serial":"E-1","variant":7})"), 400,
               "variant");
  expect_error(
      as("operator", "POST", "/api/v1/joints", R"({"serial":"E-1","variant":"x","colour":"red"})"),
      400, "colour");
  expect_error(as("operator", "POST", "/api/v1/joints", "[1]"), 400, "body");
  ASSERT_EQ(
      as("operator", "POST", "/api/v1/joints", R"({"serial":"E-1","variant":"default"})").status,
      201u);
  expect_error(as("operator", "POST", "/api/v1/joints", R"({"serial":"E-1","variant":"default"})"),
               409, "serial");
  expect_error(as("operator", "PATCH", "/api/v1/joints/E-1", R"({"serial":"E-2"})"), 400, "serial");
  expect_error(as("operator", "PATCH", "/api/v1/joints/E-1", "{}"), 400, "body");
  expect_error(as("operator", "PATCH", "/api/v1/joints/E-9", R"({"variant":"x"})"), 404, "serial");
  expect_error(as("viewer", "GET", "/api/v1/joints/E-9"), 404, "serial");
  expect_error(as("admin", "DELETE", "/api/v1/joints/E-9"), 404, "serial");

  // Calibrations.
  const std::string c = "/api/v1/joints/E-1/calibrations";
  const auto with = [](const std::string& key, const std::string& value) {
    json::object o = json::parse(kCalibration).as_object();
    if (value.empty()) {
      o.erase(key);
    } else {
      o[key] = json::parse(value);
    }
    return json::serialize(o);
  };
  expect_error(as("operator", "POST", "/api/v1/joints/E-9/calibrations", kCalibration), 404,
               "serial");
  expect_error(as("operator", "POST", c, with("sensor_serial", "")), 400, "sensor_serial");
  expect_error(as("operator", "POST", c, with("calibrated_on", R"("2026-13-01")")), 400,
               "calibrated_on");
  expect_error(as("operator", "POST", c, with("calibrated_on", R"("2026-02-30")")), 400,
               "calibrated_on");
  expect_error(as("operator", "POST", c, with("due_on", R"("1 Jan 2027")")), 400, "due_on");
  expect_error(as("operator", "POST", c, with("due_on", R"("2025-12-31")")), 400, "due_on");
  expect_error(as("operator", "POST", c, with("scale", "0")), 400, "scale");
  expect_error(as("operator", "POST", c, with("scale", R"("1")")), 400, "scale");
  expect_error(as("operator", "POST", c, with("offset_Nm", "")), 400, "offset_Nm");
  expect_error(as("operator", "POST", c, with("version", "3")), 400, "version");
  EXPECT_EQ(json::parse(as("viewer", "GET", c).body).at("calibrations").as_array().size(), 0u);

  // Acceptance.
  const std::string a = "/api/v1/acceptance";
  expect_error(as("operator", "POST", a, R"({"serial":"E-9","recipe":"default"})"), 404, "serial");
  expect_error(as("operator", "POST", a, R"({"serial":"E-1"})"), 400, "recipe");
  expect_error(as("operator", "POST", a, R"({"serial":"E-1","recipe":"none-such"})"), 400,
               "recipe");
  expect_error(as("operator", "POST", a, R"({"serial":"E-1","recipe":"default","x":1})"), 400, "x");
  expect_error(as("operator", "POST", a, R"({"serial":"E-1","recipe":"default"})"), 409,
               "calibration");
  // A calibration past its due date; a newer one that is not due lets it through.
  ASSERT_EQ(as("operator", "POST", c,
               R"({"sensor_serial":"TS-7","calibrated_on":"2025-01-01","due_on":"2026-01-01",
                   "scale":1.0,"offset_Nm":0.0})")
                .status,
            201u);
  expect_error(as("operator", "POST", a, R"({"serial":"E-1","recipe":"default"})"), 409,
               "calibration.due_on");
  EXPECT_EQ(
      json::parse(as("viewer", "GET", a + "?serial=E-1").body).at("acceptances").as_array().size(),
      0u);  // nothing was queued
  // Another variant than the recipe's, another profile than the rig's.
  ASSERT_EQ(as("operator", "POST", "/api/v1/joints", R"({"serial":"E-2","variant":"big"})").status,
            201u);
  ASSERT_EQ(as("operator", "POST", "/api/v1/joints/E-2/calibrations", kCalibration).status, 201u);
  expect_error(as("operator", "POST", a, R"({"serial":"E-2","recipe":"default"})"), 409, "recipe");
  ASSERT_EQ(
      as("operator", "PATCH", "/api/v1/joints/E-2", R"({"variant":"default","profile":"sim_1khz"})")
          .status,
      200u);
  expect_error(as("operator", "POST", a, R"({"serial":"E-2","recipe":"default"})"), 409, "profile");

  expect_error(as("viewer", "GET", a + "/999"), 404, "");
  expect_error(as("viewer", "GET", a + "/abc"), 400, "id");
  expect_error(as("viewer", "GET", a + "/999/report"), 404, "");
  expect_error(as("viewer", "GET", a + "/999/certificate"), 404, "");
  expect_error(as("viewer", "GET", a + "?serial=E-9"), 404, "serial");
  expect_error(as("viewer", "GET", "/api/v1/joints/E-9/history"), 404, "serial");
  expect_error(as("viewer", "GET", "/api/v1/joints/E-1/history?golden=E-9"), 404, "golden");
  expect_error(as("viewer", "GET", "/api/v1/joints/E-1/history?golden=E-2"), 409, "golden");
  expect_error(as("viewer", "GET", "/api/v1/joints/E-1/history?golden=,"), 400, "golden");
}

// A battery queued like any experiment and run to its end on the daemon's loop.
TEST_F(AcceptanceApi, ABatteryRunsInTheQueueAndItsStoredReportIsTheEvidence) {
  for (const char* s : {"G-1", "G-2", "N-1"}) {
    ASSERT_EQ(as("operator", "POST", "/api/v1/joints",
                 std::string(R"({"serial":")") + s + R"(","variant":"default"})")
                  .status,
              201u);
    ASSERT_EQ(
        as("operator", "POST", std::string("/api/v1/joints/") + s + "/calibrations", kCalibration)
            .status,
        201u);
  }
  const json::value recipes = json::parse(as("viewer", "GET", "/api/v1/recipes").body);
  std::string hash;
  for (const auto& r : recipes.at("recipes").as_array()) {
    if (r.at("name").as_string() == "default") hash = std::string(r.at("hash").as_string());
  }
  ASSERT_EQ(hash.size(), 64u) << recipes;

  std::vector<std::int64_t> ids;
  for (const char* s : {"G-1", "G-2", "N-1"}) {
    const HttpResult r = as("operator", "POST", "/api/v1/acceptance",
                            std::string(R"({"serial":")") + s + R"(","recipe":"default"})");
    ASSERT_EQ(r.status, 202u) << r.body;
    const json::value q = json::parse(r.body);
    EXPECT_EQ(q.at("state").as_string(), "queued");
    EXPECT_TRUE(q.at("verdict").is_null());
    EXPECT_EQ(q.at("recipe").at("hash").as_string(), hash);
    EXPECT_EQ(q.at("calibration_version").as_int64(), 1);
    ids.push_back(q.at("id").as_int64());
  }
  const json::value a = wait_end(ids[0]);
  EXPECT_EQ(a.at("state").as_string(), "finished") << a;
  EXPECT_EQ(a.at("verdict").as_string(), "PASS") << a.at("message");
  const std::vector<json::object> records = records_of(a);
  EXPECT_NO_THROW(acceptance::validate_report(records, true));
  ASSERT_FALSE(records.empty());
  // The joint record and the calibration used are in the header.
  const json::object& header = records.front();
  EXPECT_EQ(header.at("serial").as_string(), "G-1");
  EXPECT_EQ(header.at("recipe").at("sha256").as_string(), hash);
  EXPECT_EQ(header.at("joint").at("calibration").at("version").as_int64(), 1);
  EXPECT_EQ(header.at("joint").at("calibration").at("sensor_serial").as_string(), "TS-7");
  std::int64_t measurements = 0;
  for (const auto& r : records) measurements += r.at("record").as_string() == "measurement";
  EXPECT_GT(measurements, 10);
  EXPECT_EQ(a.at("counts").at("pass").as_int64(), measurements);
  // Its experiment is in the experiment list, completed.
  const std::string e = std::to_string(a.at("experiment_id").as_int64());
  const json::value experiment = json::parse(as("viewer", "GET", "/api/v1/experiments/" + e).body);
  EXPECT_EQ(experiment.at("type").as_string(), "acceptance");
  EXPECT_EQ(experiment.at("status").as_string(), "completed");
  EXPECT_EQ(as("operator", "POST", "/api/v1/experiments/" + e + "/rerun").status, 409u);

  // The NDJSON download is the stored records, one a line.
  const std::string id = std::to_string(ids[0]);
  const HttpResult report = as("viewer", "GET", "/api/v1/acceptance/" + id + "/report");
  ASSERT_EQ(report.status, 200u);
  EXPECT_EQ(report.headers.at("Content-Type"), "application/x-ndjson");
  std::vector<json::object> lines;
  for (std::size_t at = 0; at < report.body.size();) {
    const std::size_t nl = report.body.find('\n', at);
    ASSERT_NE(nl, std::string::npos) << "a last line without its newline";
    lines.push_back(json::parse(report.body.substr(at, nl - at)).as_object());
    at = nl + 1;
  }
  EXPECT_EQ(lines, records);
  // The certificate, from the stored records.
  const HttpResult cert = as("viewer", "GET", "/api/v1/acceptance/" + id + "/certificate");
  ASSERT_EQ(cert.status, 200u);
  EXPECT_EQ(cert.headers.at("Content-Type"), "text/html; charset=utf-8");
  EXPECT_NE(cert.body.find("G-1"), std::string::npos);
  EXPECT_NE(cert.body.find(hash), std::string::npos);
  EXPECT_NE(cert.body.find("<svg"), std::string::npos);
  EXPECT_EQ(cert.headers.at("Content-Security-Policy").find("script"), std::string::npos);

  // The other two end too.
  for (const auto id2 : {ids[1], ids[2]}) {
    EXPECT_EQ(wait_end(id2).at("verdict").as_string(), "PASS");
  }
  // The joint's last acceptance; the list per serial.
  const json::value joint = json::parse(as("viewer", "GET", "/api/v1/joints/G-1").body);
  EXPECT_EQ(joint.at("last_acceptance").at("id").as_int64(), ids[0]);
  EXPECT_EQ(joint.at("last_acceptance").at("verdict").as_string(), "PASS");
  const json::value list = json::parse(as("viewer", "GET", "/api/v1/acceptance?serial=G-2").body);
  ASSERT_EQ(list.at("acceptances").as_array().size(), 1u);
  EXPECT_EQ(list.at("acceptances").as_array()[0].at("id").as_int64(), ids[1]);
  // Evidence is not deleted.
  EXPECT_EQ(as("admin", "DELETE", "/api/v1/joints/G-1").status, 409u);

  // History with the golden spread of G-1 and G-2.
  const json::value h =
      json::parse(as("viewer", "GET", "/api/v1/joints/N-1/history?golden=G-1,G-2").body);
  ASSERT_EQ(h.at("acceptances").as_array().size(), 1u);
  const json::object& g = h.at("golden").at("measurements").as_object();
  EXPECT_EQ(h.at("golden").at("serials"), json::parse(R"(["G-1","G-2"])"));
  const json::array& ms = h.at("acceptances").as_array()[0].at("measurements").as_array();
  EXPECT_EQ(static_cast<std::int64_t>(ms.size()), measurements);
  for (const auto& m : ms) {
    const std::string name(m.at("name").as_string());
    ASSERT_TRUE(g.contains(name)) << name;
    const json::object& s = g.at(name).as_object();
    EXPECT_EQ(s.at("n").as_int64(), 2) << name;
    const double mean = s.at("mean").to_number<double>();
    const double sd = s.at("sd").to_number<double>();
    EXPECT_LE(s.at("min").to_number<double>(), mean);
    EXPECT_GE(s.at("max").to_number<double>(), mean);
    if (sd == 0.0 || !m.at("value").is_number()) {
      EXPECT_TRUE(m.at("golden_z").is_null()) << name;
    } else {
      EXPECT_NEAR(m.at("golden_z").to_number<double>(),
                  (m.at("value").to_number<double>() - mean) / sd, 1e-9)
          << name;
    }
  }
  // Without golden: no golden_z, golden null.
  const json::value plain = json::parse(as("viewer", "GET", "/api/v1/joints/N-1/history").body);
  EXPECT_TRUE(plain.at("golden").is_null());
  EXPECT_FALSE(plain.at("acceptances")
                   .as_array()[0]
                   .at("measurements")
                   .as_array()[0]
                   .as_object()
                   .contains("golden_z"));
}

// --- durability: paced batteries on a daemon per test ---------------------------------------

class AcceptancePacedTest : public test::DaemonTest {
 protected:
  AcceptancePacedTest() : DaemonTest("acceptance") {}
  std::int64_t queue_battery(const std::string& serial) {
    call("POST", "/api/v1/joints", R"({"serial":")" + serial + R"(","variant":"default"})", 201);
    call("POST", "/api/v1/joints/" + serial + "/calibrations", kCalibration, 201);
    return call("POST", "/api/v1/acceptance",
                R"({"serial":")" + serial + R"(","recipe":"default"})", 202)
        .at("id")
        .as_int64();
  }
  json::value acceptance(std::int64_t id) {
    return call("GET", "/api/v1/acceptance/" + std::to_string(id));
  }
  // Waits until the running battery has stored at least `n` measurements; its summary.
  json::value wait_measurements(std::int64_t id, std::int64_t n) {
    const auto end = std::chrono::steady_clock::now() + std::chrono::seconds(60);
    json::value a;
    while (std::chrono::steady_clock::now() < end) {
      a = acceptance(id);
      if (a.is_object() && a.at("counts").at("pass").as_int64() +
                                   a.at("counts").at("marginal").as_int64() +
                                   a.at("counts").at("fail").as_int64() >=
                               n) {
        return a;
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(50));
    }
    ADD_FAILURE() << "no " << n << " measurements: " << a;
    return a;
  }
  std::string wait_state(std::int64_t id) {
    const auto end = std::chrono::steady_clock::now() + std::chrono::seconds(60);
    while (std::chrono::steady_clock::now() < end) {
      std::string s(acceptance(id).at("state").as_string());
      if (s != "queued" && s != "running") return s;
      std::this_thread::sleep_for(std::chrono::milliseconds(50));
    }
    return "timeout";
  }
};

// An abort halfway: the battery ends ERROR, its finished measurements kept, the report complete.
TEST_F(AcceptancePacedTest, AnAbortHalfwayEndsErrorWithTheFinishedMeasurements) {
  start({"--pace", "realtime"});
  const std::int64_t id = queue_battery("A-1");
  const json::value before = wait_measurements(id, 4);  // past the self-check
  ASSERT_EQ(before.at("state").as_string(), "running");
  call("POST",
       "/api/v1/experiments/" + std::to_string(before.at("experiment_id").as_int64()) + "/abort",
       {}, 200);
  ASSERT_EQ(wait_state(id), "cancelled");
  const json::value a = acceptance(id);
  EXPECT_EQ(a.at("verdict"), "ERROR") << a;
  const auto records = records_of(a);
  EXPECT_NO_THROW(acceptance::validate_report(records, true));
  std::int64_t measurements = 0;
  for (const auto& r : records) measurements += r.at("record") == "measurement";
  EXPECT_GE(measurements, 4);
  EXPECT_LT(measurements, 24);  // it did not run to the end
  ASSERT_EQ(records.back().at("record"), "verdict") << records.back();
  EXPECT_EQ(records.back().at("verdict"), "error") << records.back();
  EXPECT_FALSE(records.back().at("reasons").as_array().empty());
  const json::value cert =
      call("GET", "/api/v1/acceptance/" + std::to_string(id) + "/certificate", {}, 200);
  ASSERT_TRUE(cert.is_string());
  EXPECT_NE(cert.as_string().find("A-1"), std::string::npos);
}

// kill -9 during a battery, then a restart: `interrupted`, with its partial report.
TEST_F(AcceptancePacedTest, KillDuringABatteryLeavesItInterruptedWithItsPartialReport) {
  start({"--pace", "realtime"});
  const std::int64_t id = queue_battery("K-1");
  const json::value before = wait_measurements(id, 4);
  ASSERT_EQ(before.at("state").as_string(), "running");
  const std::size_t seen = before.at("records").as_array().size();
  daemon_->kill();
  {
    db::Store store((dir_ / "lab.db").string());
    EXPECT_EQ(store.integrity_check(), "ok");
  }
  start({"--pace", "realtime"});
  const json::value a = acceptance(id);
  EXPECT_EQ(a.at("state").as_string(), "interrupted") << a;
  EXPECT_TRUE(a.at("verdict").is_null());
  const auto records = records_of(a);
  EXPECT_GE(records.size(), seen);  // every record stored before the kill is there
  EXPECT_NO_THROW(acceptance::validate_report(records, false));
  EXPECT_THROW(acceptance::validate_report(records, true), FieldError);  // no verdict
  EXPECT_EQ(records.front().at("record").as_string(), "header");
  EXPECT_EQ(a.at("counts").at("pass").as_int64() + a.at("counts").at("marginal").as_int64() +
                a.at("counts").at("fail").as_int64(),
            std::count_if(records.begin(), records.end(),
                          [](const json::object& r) { return r.at("record") == "measurement"; }));
  // The queue waits for an operator; the certificate says what there is.
  EXPECT_EQ(call("GET", "/api/v1/queue").at("paused_cause").as_string(), "interrupted");
  const auto cert = test::http_request(daemon_->port(), "GET",
                                       "/api/v1/acceptance/" + std::to_string(id) + "/certificate");
  EXPECT_EQ(cert.status, 200u);
  EXPECT_NE(cert.body.find("K-1"), std::string::npos);
}

}  // namespace
}  // namespace jointrig
