// The jointrig client verbs (submit, status, queue, cancel, abort, fetch) against a real
// jointrigd on a free loopback port with a temporary database: each verb's answer, exit code and
// --json document, and the error paths (daemon unreachable, no or a bad token, a role that may
// not, a plan the daemon rejects, an id that names nothing, a state that does not allow it).

#include <gtest/gtest.h>

#include <boost/json.hpp>
#include <chrono>
#include <filesystem>
#include <fstream>
#include <string>
#include <thread>

#include "tests/daemon/cli/run_cli.hpp"
#include "tests/support/daemon_fixture.hpp"
#include "tests/support/files.hpp"
#include "tests/support/http_client.hpp"

namespace jointrig {
namespace {

namespace json = boost::json;
namespace fs = std::filesystem;
using test::DaemonProcess;
using test::read_file;

struct Cli {
  int status = -1;
  std::string out;  ///< stdout
  std::string err;  ///< stderr
};

class CliClientTest : public test::DaemonTest {
 protected:
  CliClientTest() : DaemonTest("jointrig-client") {}
  void start(const std::vector<std::string>& args = {"--pace", "fast"}) { DaemonTest::start(args); }
  [[nodiscard]] std::string url() const {
    return "http://127.0.0.1:" + std::to_string(daemon_->port());
  }
  // `env jointrig ARGS`, with JOINTRIG_URL and JOINTRIG_TOKEN cleared unless `env` sets them.
  Cli jointrig(const std::string& args, const std::string& env = {}) {
    const fs::path err = dir_ / "stderr.txt";
    const auto r =
        test::run_command("env -u JOINTRIG_URL -u JOINTRIG_TOKEN " + env + " " +
                          std::string(JOINTRIG_CLI_PATH) + " " + args + " 2>" + err.string());
    return {r.status, r.out, read_file(err)};
  }
  // The same against the test's daemon.
  Cli client(const std::string& args, const std::string& env = {}) {
    return jointrig(args + " --url " + url(), env);
  }
  static json::object parsed(const Cli& r) {
    boost::system::error_code ec;
    const json::value v = json::parse(r.out, ec);
    EXPECT_FALSE(ec) << "stdout is not one JSON document: " << r.out;
    return !ec && v.is_object() ? v.as_object() : json::object{};
  }
  static std::string error_code(const json::object& doc) {
    const auto* e = doc.if_contains("error");
    return e != nullptr ? std::string(e->at("code").as_string()) : "";
  }
  static std::string error_field(const json::object& doc) {
    const auto* e = doc.if_contains("error");
    return e != nullptr && e->at("field").is_string() ? std::string(e->at("field").as_string())
                                                      : "";
  }
  fs::path plan_file(const std::string& name, const std::string& text) {
    fs::path p = dir_ / (name + ".json");
    std::ofstream(p) << text;
    return p;
  }
  std::string token(const std::string& role, const std::string& name) {
    const auto r =
        test::run_command(std::string(JOINTRIGD_PATH) + " token create --role " + role +
                          " --name " + name + " --json --db " + (dir_ / "lab.db").string());
    EXPECT_EQ(r.status, 0) << r.out;
    return std::string(json::parse(r.out).at("token").as_string());
  }
};

fs::path source(const std::string& rel) {
  return test::source_dir() / rel;
}

// The TTC designed for the free joint, pushed against a stiff wall: it oscillates until the
// supervisor trips (as tests/daemon/cli/cli_run_test.cpp's AnExperimentStoppedByALimitExitsOne).
// step.json's ttc_mnc against the bilateral wall: unstable (the pre-run check refuses it, so the
// plan overrides the check, as an admin may, to see the supervisor stop it).
std::string tripping_plan() {
  std::string text = read_file(source("rigs/plans/step.json"));
  text.replace(text.find(R"({"mode": "none"})"), 16, R"({"mode": "bilateral"})");
  text.insert(text.find('{') + 1, R"("override_stability": true, )");
  return text;
}

TEST_F(CliClientTest, StatusPrintsTheDaemonsStateAndItsHealthDocument) {
  start();
  const Cli text = client("status");
  EXPECT_EQ(text.status, 0) << text.err;
  EXPECT_NE(text.out.find("jointrigd "), std::string::npos) << text.out;
  EXPECT_NE(text.out.find("supervisor: ok"), std::string::npos) << text.out;
  EXPECT_NE(text.out.find("profile default"), std::string::npos) << text.out;
  EXPECT_NE(text.out.find("0 queued, running nothing"), std::string::npos) << text.out;

  const Cli j = client("status --json");
  EXPECT_EQ(j.status, 0);
  const json::object h = parsed(j);
  EXPECT_EQ(h.at("status").as_string(), "ok");
  EXPECT_EQ(h.at("supervisor").at("state").as_string(), "ok");
  EXPECT_FALSE(h.at("auth").as_bool());
  // The URL may come from JOINTRIG_URL (and --json may come before the verb).
  const Cli env = jointrig("--json status", "JOINTRIG_URL=" + url());
  EXPECT_EQ(env.status, 0) << env.err;
  EXPECT_EQ(parsed(env).at("status").as_string(), "ok");
}

TEST_F(CliClientTest, SubmitQueuesAndWaitExitsByTheVerdict) {
  start();
  const std::string plan = source("rigs/plans/step.json").string();
  const Cli queued = client("submit " + plan + " --json");
  EXPECT_EQ(queued.status, 0) << queued.err;
  const json::object e = parsed(queued);
  EXPECT_GT(e.at("id").as_int64(), 0);
  EXPECT_EQ(e.at("type").as_string(), "step");
  const Cli text = client("submit " + plan);
  EXPECT_EQ(text.status, 0) << text.err;
  EXPECT_EQ(text.out.rfind("submitted experiment #", 0), 0u) << text.out;

  // --wait: the final document, exit 0 for a completed step...
  const Cli done = client("submit " + plan + " --wait --json");
  EXPECT_EQ(done.status, 0) << done.err;
  const json::object d = parsed(done);
  EXPECT_EQ(d.at("status").as_string(), "completed") << done.out;
  EXPECT_TRUE(d.at("metrics").at("stable").as_bool());
  EXPECT_TRUE(d.at("trip").is_null());
  // ... and 1 for one the supervisor stopped, with its trip in the document and the text.
  const fs::path bad = plan_file("tripping", tripping_plan());
  const Cli tripped = client("submit " + bad.string() + " --wait --json");
  EXPECT_EQ(tripped.status, 1) << tripped.out;
  const json::object t = parsed(tripped);
  EXPECT_EQ(t.at("status").as_string(), "tripped") << tripped.out;
  EXPECT_FALSE(t.at("trip").is_null());
  // A trip is latched and pauses the queue: an admin resets it before the next run.
  ASSERT_EQ(test::http_request(daemon_->port(), "POST", "/api/v1/reset").status, 200u);
  ASSERT_EQ(test::http_request(daemon_->port(), "POST", "/api/v1/queue/resume").status, 200u);
  const Cli tripped_text = client("submit " + bad.string() + " --wait");
  EXPECT_EQ(tripped_text.status, 1);
  EXPECT_NE(tripped_text.out.find("FAILED"), std::string::npos) << tripped_text.out;
  EXPECT_NE(tripped_text.out.find("trip: "), std::string::npos) << tripped_text.out;
}

TEST_F(CliClientTest, APlanTheDaemonRejectsExitsTwoNamingItsField) {
  start();
  const fs::path p = plan_file("bad", R"({"type":"step","controller":{"type":"no_such"},
    "duration_s":0.1,"reference":{"type":"step","amplitude":1.0}})");
  const Cli r = client("submit " + p.string() + " --json");
  EXPECT_EQ(r.status, 2) << r.out;
  const json::object doc = parsed(r);
  EXPECT_EQ(error_field(doc), "controller.type") << r.out;
  const Cli text = client("submit " + p.string());
  EXPECT_EQ(text.status, 2);
  EXPECT_TRUE(text.out.empty()) << text.out;
  EXPECT_NE(text.err.find("controller.type"), std::string::npos) << text.err;
  EXPECT_NE(text.err.find("400"), std::string::npos) << text.err;
  // Nothing was queued.
  EXPECT_TRUE(parsed(client("queue --json")).at("order").as_array().empty());

  // Input the client refuses itself: a plan that is not JSON, a missing file, a bad id or URL.
  const Cli not_json = client("submit " + plan_file("text", "{type: step").string() + " --json");
  EXPECT_EQ(not_json.status, 2);
  EXPECT_EQ(error_field(parsed(not_json)), "plan");
  EXPECT_EQ(error_field(parsed(client("submit /nonexistent.json --json"))), "plan");
  const Cli bad_id = client("cancel abc --json");
  EXPECT_EQ(bad_id.status, 2);
  EXPECT_EQ(error_field(parsed(bad_id)), "id");
  const Cli bad_url = jointrig("status --url ftp://127.0.0.1 --json");
  EXPECT_EQ(bad_url.status, 2);
  EXPECT_EQ(error_field(parsed(bad_url)), "--url");
}

TEST_F(CliClientTest, CancelOfAnUnknownIdExitsTwoAndOfAnEndedOneIsRefused) {
  start();
  const Cli unknown = client("cancel 999 --json");
  EXPECT_EQ(unknown.status, 2) << unknown.out;
  EXPECT_EQ(error_field(parsed(unknown)), "id");
  const Cli unknown_text = client("cancel 999");
  EXPECT_NE(unknown_text.err.find("experiment 999"), std::string::npos) << unknown_text.err;
  EXPECT_NE(unknown_text.err.find("404"), std::string::npos) << unknown_text.err;

  const Cli done = client("submit " + source("rigs/plans/step.json").string() + " --wait --json");
  ASSERT_EQ(done.status, 0);
  const std::string id = std::to_string(parsed(done).at("id").as_int64());
  const Cli ended = client("cancel " + id + " --json");
  EXPECT_EQ(ended.status, 4) << ended.out;
  const json::object doc = parsed(ended);
  EXPECT_EQ(error_code(doc), "conflict") << ended.out;
  EXPECT_EQ(doc.at("error").at("status").as_int64(), 409);
  const Cli ended_text = client("cancel " + id);
  EXPECT_EQ(ended_text.status, 4);
  EXPECT_NE(ended_text.err.find("409"), std::string::npos) << ended_text.err;
  EXPECT_NE(ended_text.err.find("only a queued experiment"), std::string::npos) << ended_text.err;
}

TEST_F(CliClientTest, QueueShowsAPausedQueueAndCancelTakesOneOut) {
  start();
  const auto paused = test::http_request(daemon_->port(), "POST", "/api/v1/queue/pause");
  ASSERT_EQ(paused.status, 200u) << paused.body;
  const std::string plan = source("rigs/plans/step.json").string();
  const std::int64_t a = parsed(client("submit " + plan + " --json")).at("id").as_int64();
  const std::int64_t b = parsed(client("submit " + plan + " --json")).at("id").as_int64();

  const Cli q = client("queue --json");
  EXPECT_EQ(q.status, 0);
  const json::object queue = parsed(q);
  EXPECT_TRUE(queue.at("paused").as_bool());
  EXPECT_TRUE(queue.at("running").is_null());
  ASSERT_EQ(queue.at("order").as_array().size(), 2u);
  EXPECT_EQ(queue.at("order").as_array()[0].as_int64(), a);
  const Cli text = client("queue");
  EXPECT_EQ(text.status, 0) << text.err;
  EXPECT_NE(text.out.find("running: nothing"), std::string::npos) << text.out;
  EXPECT_NE(text.out.find("queued: 2 (PAUSED"), std::string::npos) << text.out;
  EXPECT_NE(text.out.find("1. #" + std::to_string(a) + " step (ttc_mnc): queued"),
            std::string::npos)
      << text.out;

  // Nothing has run: fetch has nothing to fetch yet, abort has nothing to abort.
  const Cli early = client("fetch " + std::to_string(a) + " --out " + (dir_ / "f").string());
  EXPECT_EQ(early.status, 4);
  EXPECT_NE(early.err.find("queued"), std::string::npos) << early.err;
  EXPECT_FALSE(fs::exists(dir_ / "f"));
  const Cli abort = client("abort --json");
  EXPECT_EQ(abort.status, 0) << abort.err;
  EXPECT_TRUE(parsed(abort).at("aborted").is_null());

  const Cli cancelled = client("cancel " + std::to_string(b) + " --json");
  EXPECT_EQ(cancelled.status, 0) << cancelled.out;
  EXPECT_EQ(parsed(cancelled).at("status").as_string(), "cancelled");
  const json::object after = parsed(client("queue --json"));
  ASSERT_EQ(after.at("order").as_array().size(), 1u);
  EXPECT_EQ(after.at("order").as_array()[0].as_int64(), a);
}

TEST_F(CliClientTest, FetchWritesThePlanTheRecordAndEverySample) {
  start();
  const Cli done = client("submit " + source("rigs/plans/step.json").string() + " --wait --json");
  ASSERT_EQ(done.status, 0) << done.out;
  const json::object e = parsed(done);
  const std::string id = std::to_string(e.at("id").as_int64());
  const fs::path out = dir_ / "fetched";
  const Cli r = client("fetch " + id + " --out " + out.string() + " --json");
  EXPECT_EQ(r.status, 0) << r.err;
  const json::object doc = parsed(r);
  EXPECT_EQ(doc.at("status").as_string(), "completed");
  EXPECT_EQ(fs::path(std::string(doc.at("samples").as_string())), out / "samples.csv");
  for (const char* f : {"plan.json", "experiment.json", "metrics.json", "samples.csv"}) {
    EXPECT_TRUE(fs::exists(out / f)) << f;
    EXPECT_FALSE(fs::exists(out / (std::string(f) + ".part"))) << f;
  }
  EXPECT_EQ(json::parse(read_file(out / "plan.json")), e.at("plan"));
  const json::value record = json::parse(read_file(out / "experiment.json"));
  EXPECT_EQ(record.at("id"), e.at("id"));
  EXPECT_EQ(record.at("run").at("gains"), e.at("run").at("gains"));
  EXPECT_EQ(json::parse(read_file(out / "metrics.json")), e.at("metrics"));
  // Every sample, as the API serves them.
  const auto csv = test::http_request(daemon_->port(), "GET",
                                      "/api/v1/experiments/" + id + "/samples?format=csv");
  ASSERT_EQ(csv.status, 200u);
  EXPECT_EQ(read_file(out / "samples.csv"), csv.body);
  EXPECT_EQ(doc.at("samples_bytes").as_int64(), static_cast<std::int64_t>(csv.body.size()));
  const Cli as_json = client("fetch " + id + " --out " + (dir_ / "j").string() + " --format json");
  EXPECT_EQ(as_json.status, 0) << as_json.err;
  const json::value samples = json::parse(read_file(dir_ / "j" / "samples.json"));
  EXPECT_EQ(samples.at("channels").at("tau_s_Nm").as_array().size(),
            static_cast<std::size_t>(e.at("run").at("samples").as_int64()));

  const Cli unknown = client("fetch 999 --out " + (dir_ / "none").string() + " --json");
  EXPECT_EQ(unknown.status, 2);
  EXPECT_EQ(error_field(parsed(unknown)), "id");
  EXPECT_FALSE(fs::exists(dir_ / "none"));
}

TEST_F(CliClientTest, AStoppedDaemonIsUnreachableExitThree) {
  start();
  const std::string gone = url();
  daemon_->stop();
  const Cli r = jointrig("status --json --url " + gone);
  EXPECT_EQ(r.status, 3) << r.out;
  const json::object doc = parsed(r);
  EXPECT_EQ(error_code(doc), "unreachable");
  EXPECT_TRUE(doc.at("error").at("status").is_null());
  const Cli text = jointrig("submit " + source("rigs/plans/step.json").string() + " --url " + gone);
  EXPECT_EQ(text.status, 3);
  EXPECT_TRUE(text.out.empty()) << text.out;
  EXPECT_NE(text.err.find("cannot reach the daemon at " + gone), std::string::npos) << text.err;
  EXPECT_NE(text.err.find("is jointrigd running"), std::string::npos) << text.err;
  // A name that does not resolve says so.
  const Cli dns = jointrig("queue --url http://no-such-host.invalid:8080");
  EXPECT_EQ(dns.status, 3);
  EXPECT_NE(dns.err.find("does not resolve"), std::string::npos) << dns.err;
}

TEST_F(CliClientTest, TokensAreCheckedAndEachRefusalSaysWhy) {
  start({"--pace", "fast", "--auth", "tokens"});
  const std::string viewer = token("viewer", "watcher");
  const std::string operator_ = token("operator", "lab-pc");
  const std::string plan = source("rigs/plans/step.json").string();

  const Cli none = client("queue --json");
  EXPECT_EQ(none.status, 4) << none.out;
  EXPECT_EQ(parsed(none).at("error").at("status").as_int64(), 401);
  const Cli bad = client("queue", "JOINTRIG_TOKEN=not-a-token");
  EXPECT_EQ(bad.status, 4);
  EXPECT_NE(bad.err.find("401"), std::string::npos) << bad.err;
  EXPECT_NE(bad.err.find("--token or JOINTRIG_TOKEN"), std::string::npos) << bad.err;

  const Cli watcher = client("submit " + plan + " --json --token " + viewer);
  EXPECT_EQ(watcher.status, 4) << watcher.out;
  EXPECT_EQ(parsed(watcher).at("error").at("status").as_int64(), 403);
  const Cli watcher_text = client("submit " + plan + " --token " + viewer);
  EXPECT_NE(watcher_text.err.find("403"), std::string::npos) << watcher_text.err;
  EXPECT_NE(watcher_text.err.find("may not"), std::string::npos) << watcher_text.err;
  EXPECT_EQ(client("queue --json --token " + viewer).status, 0);

  const Cli op = client("submit " + plan + " --wait --json", "JOINTRIG_TOKEN=" + operator_);
  EXPECT_EQ(op.status, 0) << op.out;
  EXPECT_EQ(parsed(op).at("submitted_by").as_string(), "lab-pc");
}

// A paced daemon, so that the experiment runs long enough to be seen and aborted.
class CliClientPacedTest : public CliClientTest {};

TEST_F(CliClientPacedTest, AbortStopsTheRunningExperiment) {
  start({"--pace", "realtime"});
  json::value longer = json::parse(read_file(source("rigs/plans/backdrive.json")));
  longer.as_object()["duration_s"] = 20.0;
  const fs::path p = plan_file("long", json::serialize(longer));
  const std::int64_t id = parsed(client("submit " + p.string() + " --json")).at("id").as_int64();
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(30);
  json::object q;
  while (std::chrono::steady_clock::now() < deadline) {
    q = parsed(client("queue --json"));
    if (q.at("running").is_int64()) break;
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
  }
  ASSERT_TRUE(q.at("running").is_int64()) << json::serialize(q);
  EXPECT_EQ(q.at("running").as_int64(), id);
  const Cli text = client("queue");
  EXPECT_NE(text.out.find("running: #" + std::to_string(id) + " backdrive"), std::string::npos)
      << text.out;
  // Cancel is for queued experiments: the daemon says to abort instead.
  const Cli cancel = client("cancel " + std::to_string(id));
  EXPECT_EQ(cancel.status, 4);
  EXPECT_NE(cancel.err.find("abort it instead"), std::string::npos) << cancel.err;

  const Cli abort = client("abort --json");
  EXPECT_EQ(abort.status, 0) << abort.err;
  EXPECT_EQ(parsed(abort).at("aborted").at("id").as_int64(), id);
  const Cli again = client("abort " + std::to_string(id) + " --json");
  EXPECT_EQ(again.status, 4) << again.out;
  EXPECT_EQ(parsed(again).at("error").at("status").as_int64(), 409);
}

}  // namespace
}  // namespace jointrig
