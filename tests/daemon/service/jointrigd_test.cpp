// jointrigd end to end: a real daemon on a free loopback port with a temporary database,
// driven over HTTP (tests/support/http_client.hpp). Slow-ish: paced experiments run in real time.

#include <SQLiteCpp/SQLiteCpp.h>
#include <gtest/gtest.h>

#include <boost/json.hpp>
#include <chrono>
#include <cstdlib>
#include <set>
#include <sstream>
#include <thread>

#include "db/store.hpp"
#include "tests/daemon/cli/run_cli.hpp"
#include "tests/support/daemon_fixture.hpp"
#include "tests/support/files.hpp"
#include "tests/support/http_client.hpp"
#include "tests/support/temp_dir.hpp"

namespace jointrig {
namespace {

namespace json = boost::json;
namespace fs = std::filesystem;
using test::DaemonProcess;
using test::http_request;

using test::source_dir;

using test::read_file;

class JointrigdTest : public test::DaemonTest {
 protected:
  JointrigdTest() : DaemonTest("jointrigd") {}
  std::int64_t submit(const std::string& plan) {
    return call("POST", "/api/v1/experiments", plan, 201).at("id").as_int64();
  }
  void wait_status(std::int64_t id, const std::string& want, double timeout_s = 30.0) {
    const auto end = std::chrono::steady_clock::now() + std::chrono::duration<double>(timeout_s);
    while (std::chrono::steady_clock::now() < end && status(id) != want) {
      std::this_thread::sleep_for(std::chrono::milliseconds(20));
    }
    ASSERT_EQ(status(id), want);
  }
  // Samples as CSV, parsed into named columns.
  std::map<std::string, std::vector<double>> csv(const std::string& text) {
    std::istringstream in(text);
    std::string line;
    std::getline(in, line);
    std::vector<std::string> names;
    std::stringstream hs(line);
    for (std::string n; std::getline(hs, n, ',');) names.push_back(n);
    std::map<std::string, std::vector<double>> cols;
    while (std::getline(in, line)) {
      std::stringstream ls(line);
      std::size_t i = 0;
      for (std::string v; std::getline(ls, v, ','); ++i)
        cols[names.at(i)].push_back(std::strtod(v.c_str(), nullptr));
    }
    return cols;
  }
  std::map<std::string, std::vector<double>> samples(std::int64_t id,
                                                     const std::string& query = "") {
    const auto r =
        http_request(daemon_->port(), "GET",
                     "/api/v1/experiments/" + std::to_string(id) + "/samples?format=csv" + query);
    EXPECT_EQ(r.status, 200u) << r.body;
    return csv(r.body);
  }
};

// Tests that start the daemon with --pace realtime: their experiments take real time, so the
// name carries "Paced" and ctest labels them slow (tests/CMakeLists.txt).
class JointrigdPacedTest : public JointrigdTest {};

// The same plan gives bit-identical samples whether the daemon runs it (real-time thread,
// supervisor, recorder, store, HTTP) or `jointrig run` does offline. The frf plan turns the
// supervisor's instability trip off (its multisine through the resonance looks like a growing
// oscillation): the daemon honours that as the offline run does.
TEST_F(JointrigdTest, SamplesEqualTheOfflineRun) {
  start({"--pace", "fast"});
  for (const std::string type : {"step", "backdrive", "contact", "frf"}) {
    SCOPED_TRACE(type);
    const fs::path plan = source_dir() / "rigs" / "plans" / (type + ".json");
    const std::int64_t id = submit(read_file(plan));
    ASSERT_EQ(wait_final(id), "completed") << daemon_->log();
    // The daemon stores every sample; the frf plan's recording.decimation (8) shapes the
    // offline samples.csv, and the samples endpoint decimates the same way on request.
    const auto online = samples(id, type == "frf" ? "&decimate=8" : "");

    const fs::path out = dir_ / ("offline-" + type);
    const std::string cmd = std::string(JOINTRIG_CLI_PATH) + " run " + plan.string() + " --out " +
                            out.string() + " --json > /dev/null";
    ASSERT_EQ(std::system(cmd.c_str()), 0);
    const auto offline = csv(read_file(out / "samples.csv"));
    ASSERT_FALSE(offline.empty());
    for (const auto& [name, values] : offline) {
      ASSERT_TRUE(online.count(name)) << name;
      const auto& got = online.at(name);
      ASSERT_EQ(got.size(), values.size()) << name;
      for (std::size_t i = 0; i < values.size(); ++i) {
        ASSERT_EQ(got[i], values[i]) << name << " sample " << i;
      }
    }
    const auto e = call("GET", "/api/v1/experiments/" + std::to_string(id));
    // The same metrics, although the daemon keeps in memory only the channels they read.
    const auto offline_metrics = json::parse(read_file(out / "metrics.json")).at("metrics");
    ASSERT_TRUE(e.at("metrics").is_object()) << e;
    for (const auto& [k, v] : offline_metrics.as_object()) {
      ASSERT_TRUE(e.at("metrics").as_object().contains(k)) << k;
      EXPECT_EQ(e.at("metrics").at(k), v) << k;
    }
    // Every tick's frame reached the store (fast mode waits for the recorder, never drops).
    const auto& run = e.at("run");
    EXPECT_EQ(run.at("timing").at("dropped_frames").as_int64(), 0) << run;
    EXPECT_EQ(run.at("samples").as_int64(), run.at("timing").at("ticks").as_int64()) << run;
    EXPECT_EQ(static_cast<std::size_t>(run.at("samples").as_int64()),
              online.begin()->second.size() * (type == "frf" ? 8 : 1));  // 132000 % 8 == 0
    // The simulated rig has no bus: its health is null (not zeros), in the run and on /rig.
    ASSERT_TRUE(run.at("timing").as_object().contains("rig_health")) << run;
    EXPECT_TRUE(run.at("timing").at("rig_health").is_null()) << run;
    const auto rig = call("GET", "/api/v1/rig");
    EXPECT_TRUE(rig.at("timing").at("last_run").at("rig_health").is_null()) << rig;
    EXPECT_TRUE(rig.at("timing").at("since_start").at("rig_health").is_null()) << rig;
    EXPECT_EQ(call("GET", "/api/v1/health").at("rig"), "sim");
    for (const auto& w : e.at("warnings").as_array()) EXPECT_NE(w.at("code"), "bus_degraded") << w;
  }
}

// The WebSocket stream carries the running experiment's telemetry at >= 200 Hz, contiguous, and
// its timing about once a second.
TEST_F(JointrigdPacedTest, StreamCarriesLiveTelemetryAndTiming) {
  start({"--pace", "realtime"});
  std::vector<std::string> got;
  std::thread reader(
      [&] { got = test::websocket_read(daemon_->port(), "/api/v1/stream", 100, 20000); });
  std::this_thread::sleep_for(std::chrono::milliseconds(200));  // the reader connects
  json::value plan = json::parse(read_file(source_dir() / "rigs/plans/backdrive.json"));
  plan.as_object()["duration_s"] = 3.0;
  const std::int64_t id = submit(json::serialize(plan));
  reader.join();
  std::size_t samples = 0;
  double first_t = -1.0, last_t = 0.0, dt = 0.0;
  bool timing = false;
  bool progress = false;
  for (const auto& text : got) {
    const json::object m = json::parse(text).as_object();
    const std::string type(m.at("type").as_string());
    if (type == "timing") {
      timing = true;
      EXPECT_GT(m.at("ticks").as_int64(), 0);
      EXPECT_TRUE(m.at("wakeup_latency_us").as_object().contains("p99"));
      // Progress, read off the live samples: point k of N, elapsed and remaining time.
      if (const auto* p = m.if_contains("progress"); p != nullptr && p->is_object()) {
        progress = true;
        EXPECT_EQ(p->at("point").as_int64(), 1) << *p;
        EXPECT_EQ(p->at("points").as_int64(), 1) << *p;
        EXPECT_EQ(p->at("ticks").as_int64(), 24000) << *p;  // 3 s at 8 kHz
        EXPECT_DOUBLE_EQ(p->at("duration_s").as_double(), 3.0) << *p;
        const double elapsed = p->at("elapsed_s").as_double();
        EXPECT_GT(elapsed, 0.0) << *p;
        EXPECT_LE(elapsed, 3.0) << *p;
        EXPECT_NEAR(p->at("remaining_s").as_double(), 3.0 - elapsed, 1e-9) << *p;
      }
    }
    if (type != "telemetry") continue;
    EXPECT_EQ(m.at("experiment").as_int64(), id);
    dt = m.at("dt_s").as_double();
    const std::size_t n = m.at("channels").at("tau_s_Nm").as_array().size();
    EXPECT_EQ(m.at("channels").at("a_l_rad_s2").as_array().size(), n);
    if (first_t < 0.0) first_t = m.at("t_s").as_double();
    last_t = m.at("t_s").as_double() + dt * static_cast<double>(n);
    samples += n;
  }
  ASSERT_EQ(got.size(), 100u);
  EXPECT_TRUE(timing);
  EXPECT_TRUE(progress);
  ASSERT_GT(samples, 100u);
  EXPECT_LE(dt, 1.0 / 200.0);
  // Contiguous: as many samples as the time they span at dt, i.e. at least 200 per second.
  EXPECT_NEAR(static_cast<double>(samples), (last_t - first_t) / dt, 1.0);
}

// GET /plans/examples serves every plan of rigs/plans as it is in the source tree, and each one
// is accepted as submitted (the dashboard's "load an example plan").
TEST_F(JointrigdTest, ServesTheExamplePlans) {
  start({"--pace", "fast"});
  call("POST", "/api/v1/queue/pause", {}, 200);
  const auto got = call("GET", "/api/v1/plans/examples");
  std::set<std::string> files;
  for (const auto& e : fs::directory_iterator(source_dir() / "rigs" / "plans")) {
    if (e.path().extension() == ".json") files.insert(e.path().filename().string());
  }
  std::set<std::string> served;
  for (const auto& p : got.at("plans").as_array()) {
    const std::string file(p.at("file").as_string());
    served.insert(file);
    EXPECT_EQ(p.at("plan"), json::parse(read_file(source_dir() / "rigs" / "plans" / file))) << file;
    (void)submit(json::serialize(p.at("plan")));
  }
  EXPECT_EQ(served, files);
  EXPECT_FALSE(files.empty());
}

// The list is answered from a cache; every change of the store shows in the next answer.
TEST_F(JointrigdTest, TheExperimentListFollowsEveryChange) {
  start({"--pace", "fast"});
  const std::string step = read_file(source_dir() / "rigs/plans/step.json");
  call("POST", "/api/v1/queue/pause", {}, 200);
  EXPECT_EQ(call("GET", "/api/v1/experiments").at("total").as_int64(), 0);
  const std::int64_t a = submit(step);
  const std::int64_t b = submit(step);
  const auto item = [&](const json::value& list, std::size_t i) {
    return list.at("items").as_array().at(i);
  };
  auto l = call("GET", "/api/v1/experiments");
  EXPECT_EQ(l.at("total").as_int64(), 2);
  EXPECT_EQ(item(l, 0).at("id").as_int64(), b);
  EXPECT_EQ(item(l, 0).at("status").as_string(), "queued");
  EXPECT_EQ(item(l, 0).at("queue_position").as_int64(), 1);

  call("POST", "/api/v1/experiments/" + std::to_string(a) + "/cancel", {}, 200);
  l = call("GET", "/api/v1/experiments");
  EXPECT_EQ(item(l, 1).at("status").as_string(), "cancelled");
  EXPECT_EQ(item(l, 0).at("queue_position").as_int64(), 0);

  call("POST", "/api/v1/queue/resume", {}, 200);
  ASSERT_EQ(wait_final(b), "completed");
  l = call("GET", "/api/v1/experiments?status=completed");
  EXPECT_EQ(l.at("total").as_int64(), 1);
  EXPECT_EQ(item(l, 0).at("id").as_int64(), b);
  EXPECT_EQ(item(l, 0).at("run").at("samples").as_int64(), 2800);  // 0.35 s at 8 kHz
  EXPECT_EQ(call("GET", "/api/v1/experiments?offset=1&limit=1").at("items").as_array().size(), 1u);
  EXPECT_TRUE(call("GET", "/api/v1/experiments?offset=2").at("items").as_array().empty());
}

TEST_F(JointrigdTest, BadRequestsChangeNothing) {
  start({"--pace", "fast"});
  const auto r = http_request(daemon_->port(), "POST", "/api/v1/experiments",
                              R"({"type":"step","controller":{"type":"ttc_mnc"},"duration_s":-1})");
  EXPECT_EQ(r.status, 400u) << r.body;
  const auto err = json::parse(r.body).at("error");
  EXPECT_FALSE(err.at("field").is_null()) << r.body;
  EXPECT_EQ(http_request(daemon_->port(), "POST", "/api/v1/experiments",
                         R"({"type":"warp","duration_s":1})")
                .status,
            400u);
  EXPECT_EQ(call("GET", "/api/v1/experiments").at("total").as_int64(), 0);
  call("GET", "/api/v1/experiments/42", {}, 404);
  const std::int64_t id = submit(read_file(source_dir() / "rigs/plans/step.json"));
  ASSERT_EQ(wait_final(id), "completed");
  call("POST", "/api/v1/experiments/" + std::to_string(id) + "/cancel", {}, 409);
  EXPECT_EQ(status(id), "completed");
}

// SIGKILL during an experiment: the database stays sound, the run becomes interrupted with its
// partial samples, the queue keeps its order, the completed run is intact.
TEST_F(JointrigdPacedTest, CrashDuringAnExperimentLosesNothing) {
  start({"--pace", "realtime"});
  const std::string quick = read_file(source_dir() / "rigs/plans/step.json");
  const std::int64_t done = submit(quick);
  ASSERT_EQ(wait_final(done), "completed");
  const auto done_samples = samples(done);
  // A long back-drive test (the torsion torque held at zero, one push): a 4 N m step would
  // spin the free load up to its velocity limit within half a second.
  json::value longer = json::parse(read_file(source_dir() / "rigs/plans/backdrive.json"));
  longer.as_object()["duration_s"] = 20.0;
  const std::int64_t running = submit(json::serialize(longer));
  wait_status(running, "running");
  const std::int64_t q1 = submit(quick);
  const std::int64_t q2 = submit(quick);
  call("POST", "/api/v1/queue/pause", {}, 200);
  // Kill once more than one chunk (4096 samples) is stored, however slow the machine is.
  const std::string target =
      "/api/v1/experiments/" + std::to_string(running) + "/samples?format=csv&channels=tau_s_Nm";
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(60);
  for (;;) {
    const auto r = http_request(daemon_->port(), "GET", target);
    if (r.status == 200 && csv(r.body)["tau_s_Nm"].size() > 4096u) break;
    ASSERT_LT(std::chrono::steady_clock::now(), deadline) << "no second chunk: " << r.body;
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
  }
  ASSERT_EQ(status(running), "running");
  daemon_->kill();

  {
    db::Store store((dir_ / "lab.db").string());
    EXPECT_EQ(store.integrity_check(), "ok");
  }
  start({"--pace", "realtime"});
  EXPECT_EQ(status(running), "interrupted");
  const auto partial = samples(running);
  ASSERT_TRUE(partial.count("tau_s_Nm"));
  EXPECT_GT(partial.at("tau_s_Nm").size(), 4096u);
  EXPECT_LT(partial.at("tau_s_Nm").size(), 20u * 8000u);
  const auto q = call("GET", "/api/v1/queue");
  ASSERT_EQ(q.at("order").as_array().size(), 2u);
  EXPECT_EQ(q.at("order").as_array()[0].as_int64(), q1);
  EXPECT_EQ(q.at("order").as_array()[1].as_int64(), q2);
  EXPECT_EQ(status(done), "completed");
  EXPECT_EQ(samples(done), done_samples);
}

// One daemon per database: a second jointrigd on the same file refuses to start, names the
// first one's PID, exits non-zero, and leaves the first one's running experiment alone.
TEST_F(JointrigdTest, ASecondDaemonOnTheSameDatabaseRefusesNamingTheHolder) {
  start({"--pace", "realtime"});
  json::value longer = json::parse(read_file(source_dir() / "rigs/plans/backdrive.json"));
  longer.as_object()["duration_s"] = 20.0;
  const std::int64_t running = submit(json::serialize(longer));
  wait_status(running, "running");
  // A second daemon that did start would run until killed: `timeout` ends it (status 124).
  const auto second = test::run_command("timeout -s KILL 20 " + std::string(JOINTRIGD_PATH) +
                                        " --db " + (dir_ / "lab.db").string() +
                                        " --http 127.0.0.1:0 --no-dashboard 2>&1 < /dev/null");
  EXPECT_EQ(second.status, 1) << second.out;  // jointrigd's "failed" exit status
  EXPECT_NE(second.out.find("PID " + std::to_string(daemon_->pid())), std::string::npos)
      << second.out;
  EXPECT_EQ(status(running), "running");
  call("POST", "/api/v1/experiments/" + std::to_string(running) + "/abort", {}, 200);
}

// An e-stop over HTTP trips the running experiment: from the trip tick on, both commands are
// zero; the trip is latched, the queue will not resume until an admin resets it.
TEST_F(JointrigdPacedTest, EstopZeroesCommandsAndLatchesUntilReset) {
  start({"--pace", "realtime"});
  // ERRC pressing 2 N m into the rubber block: at rest in contact, so nothing but the e-stop can
  // trip it (a step on the free load would spin it up to the velocity limit within a second).
  const std::string plan = R"({"type":"step","controller":{"type":"errc_ltc"},
    "rig":{"environment":{"mode":"unilateral"}},"duration_s":10.0,
    "reference":{"type":"step","amplitude":2.0,"start_s":0.02}})";
  const std::int64_t id = submit(plan);
  wait_status(id, "running");
  std::this_thread::sleep_for(std::chrono::milliseconds(500));
  const auto h = call("POST", "/api/v1/estop", {}, 200);
  EXPECT_EQ(h.at("supervisor").at("state").as_string(), "tripped");
  ASSERT_EQ(wait_final(id), "tripped");
  const auto e = call("GET", "/api/v1/experiments/" + std::to_string(id));
  ASSERT_FALSE(e.at("trip").is_null()) << e;
  EXPECT_EQ(e.at("trip").at("reason").as_string(), "estop");
  const auto trip_tick = static_cast<std::size_t>(e.at("trip").at("tick").as_int64());
  const auto s = samples(id, "&channels=iq_ref_A,tau_d_cmd_Nm");
  const auto& iq = s.at("iq_ref_A");
  ASSERT_GT(iq.size(), trip_tick);
  EXPECT_NE(iq[trip_tick - 1], 0.0);
  for (std::size_t k = trip_tick; k < iq.size(); ++k) {
    ASSERT_EQ(iq[k], 0.0) << k;
    ASSERT_EQ(s.at("tau_d_cmd_Nm")[k], 0.0) << k;
  }
  // Latched: the next experiment waits, resume is refused until reset.
  const std::int64_t next = submit(read_file(source_dir() / "rigs/plans/step.json"));
  std::this_thread::sleep_for(std::chrono::milliseconds(300));
  EXPECT_EQ(status(next), "queued");
  call("POST", "/api/v1/queue/resume", {}, 409);
  EXPECT_EQ(status(next), "queued");
  call("POST", "/api/v1/reset", {}, 200);
  call("POST", "/api/v1/reset", {}, 409);
  call("POST", "/api/v1/queue/resume", {}, 200);
  EXPECT_EQ(wait_final(next), "completed");
}

// Conventional RRC load-side torque control at K_e = 5.5 K_en is unstable (Table 2.1): the
// supervisor trips on the growing oscillation before the torsion torque reaches its limit.
TEST_F(JointrigdTest, UnstableRrcTripsOnInstabilityBeforeTheLimit) {
  start({"--pace", "fast"});
  // Unstable at 5.5 K_en, as the pre-run check says: run anyway (--auth none: the caller is
  // admin), for the supervisor to stop it.
  const std::string plan = R"({"type":"step","controller":{"type":"rrc_ltc"},
    "override_stability":true,
    "rig":{"ideal":true,"plant":{"Ds_Nms_rad":0},
           "environment":{"mode":"bilateral","Ke_Nm_rad":14256.0,"De_Nms_rad":0}},
    "duration_s":4.0,"reference":{"type":"step","amplitude":4.0,"start_s":0.1}})";
  const std::int64_t id = submit(plan);
  ASSERT_EQ(wait_final(id), "tripped") << daemon_->log();
  const auto e = call("GET", "/api/v1/experiments/" + std::to_string(id));
  EXPECT_EQ(e.at("trip").at("reason").as_string(), "instability") << e;
  const auto s = samples(id, "&channels=tau_s_Nm");
  double peak = 0.0;
  for (const double v : s.at("tau_s_Nm")) peak = std::max(peak, std::abs(v));
  EXPECT_LT(peak, 30.0);
  EXPECT_GT(peak, 4.0);  // it did oscillate beyond the command
}

// --- Honest verdicts (issue 11) ----------------------------------------------------------------

// The API gives the same verdict as `jointrig run`: a ke_sweep whose 5.5 K_en point trips is
// `tripped`, with the trip on the experiment and on its point, and the daemon's log says so.
TEST_F(JointrigdTest, ATrippingKeSweepIsTrippedWithItsTripOnThePoint) {
  start({"--pace", "fast"});
  const std::int64_t id = submit(read_file(source_dir() / "rigs/plans/ke_sweep_rrc.json"));
  ASSERT_EQ(wait_final(id), "tripped") << daemon_->log();
  const auto e = call("GET", "/api/v1/experiments/" + std::to_string(id));
  EXPECT_EQ(e.at("trip").at("reason").as_string(), "instability") << e;
  EXPECT_FALSE(e.at("verdict").at("passed").as_bool()) << e;
  const auto& reasons = e.at("verdict").at("reasons").as_array();
  ASSERT_FALSE(reasons.empty());
  EXPECT_EQ(
      std::string(reasons[0].as_string()).rfind("point 2 (K_e/K_en 5.5): tripped: instability", 0),
      0u)
      << reasons;
  const auto& points = e.at("metrics").at("points").as_array();
  ASSERT_EQ(points.size(), 2u);
  EXPECT_TRUE(points[0].at("stable").as_bool());
  EXPECT_EQ(points[1].at("trip").at("reason").as_string(), "instability");
  EXPECT_GT(points[1].at("trip").at("tick").to_number<std::int64_t>(), 0);
  // The queue paused on the trip and says why.
  const auto q = call("GET", "/api/v1/queue");
  EXPECT_TRUE(q.at("paused").as_bool());
  EXPECT_EQ(q.at("paused_cause").as_string(), "trip") << q;
  // The log has the experiment's start, trip and end.
  const std::string log = daemon_->log();
  const std::string n = "experiment " + std::to_string(id);
  EXPECT_NE(log.find(n + " (ke_sweep, rrc_ltc): started"), std::string::npos) << log;
  EXPECT_NE(log.find(n + ": tripped (instability) at tick"), std::string::npos) << log;
  EXPECT_NE(log.find(n + ": tripped: instability"), std::string::npos) << log;
}

// A met run whose expectation fails is `failed`, with PASS/FAIL and the limit in its JSON.
TEST_F(JointrigdTest, AFailedExpectationFailsTheExperiment) {
  start({"--pace", "fast"});
  json::value plan = json::parse(read_file(source_dir() / "rigs/plans/step.json"));
  plan.as_object()["expect"] =
      json::parse(R"({"overshoot_pct": {"max": 50}, "settling_time_s": {"max": 1e-4}})");
  const std::int64_t id = submit(json::serialize(plan));
  ASSERT_EQ(wait_final(id), "failed") << daemon_->log();
  const auto e = call("GET", "/api/v1/experiments/" + std::to_string(id));
  EXPECT_NE(std::string(e.at("error").as_string()).find("expect.settling_time_s: "),
            std::string::npos)
      << e;
  const auto& ex = e.at("expectations").as_array();
  ASSERT_EQ(ex.size(), 2u) << e;
  EXPECT_EQ(ex[0].at("status").as_string(), "pass");
  EXPECT_EQ(ex[1].at("status").as_string(), "fail");
  EXPECT_EQ(ex[1].at("max").as_double(), 1e-4);
  EXPECT_FALSE(e.at("verdict").at("passed").as_bool());
  // A bad expectation is a 400 naming the field, and nothing is queued.
  plan.as_object()["expect"] = json::parse(R"({"overshoot_pct": {"min": 6, "max": 5}})");
  const auto bad = call("POST", "/api/v1/experiments", json::serialize(plan), 400);
  EXPECT_EQ(bad.at("error").at("field").as_string(), "expect.overshoot_pct.max") << bad;
  plan.as_object()["expect"] = json::parse(R"({"gbf_low_db": {"max": 5}})");
  EXPECT_EQ(call("POST", "/api/v1/experiments", json::serialize(plan), 400)
                .at("error")
                .at("field")
                .as_string(),
            "expect.gbf_low_db");
}

// After a restart that interrupted a run (kill -9 mid-run), the queue stays paused until an
// operator resumes it, and says why; resuming runs what was queued.
TEST_F(JointrigdPacedTest, AnInterruptedRunLeavesTheQueuePausedAfterRestart) {
  start({"--pace", "realtime"});
  json::value longer = json::parse(read_file(source_dir() / "rigs/plans/backdrive.json"));
  longer.as_object()["duration_s"] = 20.0;
  const std::int64_t running = submit(json::serialize(longer));
  const std::int64_t next = submit(read_file(source_dir() / "rigs/plans/step.json"));
  wait_status(running, "running");
  std::this_thread::sleep_for(std::chrono::milliseconds(300));
  daemon_->kill();

  start({"--pace", "realtime"});
  EXPECT_EQ(status(running), "interrupted");
  const auto q = call("GET", "/api/v1/queue");
  EXPECT_TRUE(q.at("paused").as_bool()) << q;
  EXPECT_EQ(q.at("paused_cause").as_string(), "interrupted") << q;
  EXPECT_NE(std::string(q.at("paused_reason").as_string())
                .find("experiment " + std::to_string(running) + " was interrupted"),
            std::string::npos)
      << q;
  std::this_thread::sleep_for(std::chrono::milliseconds(500));
  EXPECT_EQ(status(next), "queued");
  const auto resumed = call("POST", "/api/v1/queue/resume", {}, 200);
  EXPECT_FALSE(resumed.at("paused").as_bool());
  EXPECT_TRUE(resumed.at("paused_cause").is_null());
  EXPECT_EQ(wait_final(next), "completed") << daemon_->log();
}

// --- The web API's hardening (issue 12) --------------------------------------------------------

// `jointrigd token ARGS --db <the test's database>`: its stdout.
std::string token_cli(const fs::path& db, const std::string& args) {
  const auto r = test::run_command(std::string(JOINTRIGD_PATH) + " token " + args + " --db " +
                                   db.string() + " 2>&1");
  EXPECT_EQ(r.status, 0) << args << ": " << r.out;
  return r.out;
}

test::HttpResult as(unsigned short port, const std::string& token, const std::string& method,
                    const std::string& target, const std::string& body = {}) {
  std::map<std::string, std::string> h;
  if (!token.empty()) h["Authorization"] = "Bearer " + token;
  return http_request(port, method, target, body, h);
}

// Revoking the last token used to turn authentication off: every caller became admin. In token
// mode the daemon stays in token mode with zero tokens; only the local CLI can make a new one.
TEST_F(JointrigdTest, TokenModeSurvivesRevokingTheLastToken) {
  start({"--auth", "tokens", "--pace", "fast"});
  const auto port = daemon_->port();
  EXPECT_EQ(as(port, "", "GET", "/api/v1/experiments").status, 401u);
  EXPECT_TRUE(call("GET", "/api/v1/health").at("auth").as_bool());
  const std::string secret(
      json::parse(token_cli(dir_ / "lab.db", "create --role admin --name owner --json"))
          .at("token")
          .as_string());
  EXPECT_EQ(as(port, secret, "GET", "/api/v1/experiments").status, 200u);
  token_cli(dir_ / "lab.db", "revoke owner");
  EXPECT_EQ(as(port, "", "GET", "/api/v1/experiments").status, 401u);
  EXPECT_EQ(as(port, secret, "GET", "/api/v1/experiments").status, 401u);
  EXPECT_EQ(as(port, "", "POST", "/api/v1/tokens", R"({"name":"intruder","role":"admin"})").status,
            401u);
  EXPECT_TRUE(call("GET", "/api/v1/health").at("auth").as_bool());
}

TEST_F(JointrigdTest, NoAuthOnANonLoopbackAddressIsRefusedAtStart) {
  const auto r =
      test::run_command(std::string(JOINTRIGD_PATH) + " --db " + (dir_ / "lab.db").string() +
                        " --http 0.0.0.0:0 --auth none --check 2>&1");
  EXPECT_EQ(r.status, 2) << r.out;
  EXPECT_NE(r.out.find("--auth"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("loopback"), std::string::npos) << r.out;
}

// Without tokens (loopback), a page on any site could POST text/plain (no CORS preflight) and
// submit, reset a trip, resume the queue or create a token. Each is refused; nothing changed.
TEST_F(JointrigdTest, CrossSitePagesCannotDriveTheNoTokenDaemon) {
  start({"--pace", "fast"});
  const auto port = daemon_->port();
  const std::string plan = read_file(source_dir() / "rigs" / "plans" / "backdrive.json");
  const std::map<std::string, std::string> cross_site = {{"Origin", "http://evil.example"},
                                                         {"Content-Type", "text/plain"}};
  for (const auto& [target, body] : std::vector<std::pair<std::string, std::string>>{
           {"/api/v1/experiments", plan},
           {"/api/v1/reset", ""},
           {"/api/v1/queue/resume", ""},
           {"/api/v1/tokens", R"({"name":"x","role":"admin"})"}}) {
    const auto r = http_request(port, "POST", target, body, cross_site);
    EXPECT_EQ(r.status, 403u) << target << ": " << r.body;
    // The same without Origin (a form from a sandboxed frame sends "null"; curl sends none):
    // the body is still not JSON.
    if (!body.empty()) {
      EXPECT_EQ(http_request(port, "POST", target, body, {{"Content-Type", "text/plain"}}).status,
                415u)
          << target;
    }
  }
  // DNS rebinding: the attacker's name resolving to 127.0.0.1.
  EXPECT_EQ(http_request(port, "GET", "/api/v1/experiments", {},
                         {{"Host", "rebind.evil.example:" + std::to_string(port)}})
                .status,
            421u);
  EXPECT_EQ(call("GET", "/api/v1/experiments").at("total").as_int64(), 0);
  EXPECT_EQ(
      json::parse(http_request(port, "GET", "/api/v1/tokens").body).at("tokens").as_array().size(),
      0u);
}

// A database error while the token is checked (SQLite::Exception) ended the daemon through
// std::terminate. It is a 500 with the JSON error body, and the daemon goes on.
TEST_F(JointrigdTest, DatabaseErrorWhileAuthenticatingIs500) {
  start({"--auth", "tokens", "--pace", "fast"});
  const std::string secret(
      json::parse(token_cli(dir_ / "lab.db", "create --role viewer --name v --json"))
          .at("token")
          .as_string());
  {
    SQLite::Database db((dir_ / "lab.db").string(), SQLite::OPEN_READWRITE);
    db.exec("DROP TABLE tokens");
  }
  const auto r = as(daemon_->port(), secret, "GET", "/api/v1/experiments");
  EXPECT_EQ(r.status, 500u) << r.body;
  EXPECT_EQ(json::parse(r.body).at("error").at("code").as_string(), "internal");
  EXPECT_EQ(call("GET", "/api/v1/health", {}, 200).at("status").as_string(), "ok");
}

}  // namespace
}  // namespace jointrig

namespace jointrig {
namespace {

// With realtime.setup = "enforce" (the default for hardware rigs) a daemon whose loop cannot be
// pinned, locked or made SCHED_FIFO refuses to run; with "warn" it says so and runs.
TEST(JointrigdRtSetup, EnforceRefusesToRunWithoutTheRealTimeSetup) {
  test::TempDir dir;
  const std::string daemon =
      std::string(JOINTRIGD_PATH) + " --db " + dir.file("lab.db") +
      " --http 127.0.0.1:0 --no-dashboard --rt-cpu 1000";  // no such CPU to pin to
  const auto refused = test::run_command("timeout 60 " + daemon + " --rt-setup enforce 2>&1");
  EXPECT_EQ(refused.status, 1) << refused.out;
  EXPECT_NE(refused.out.find("realtime.setup is \"enforce\""), std::string::npos) << refused.out;
  EXPECT_NE(refused.out.find("CPU 1000"), std::string::npos) << refused.out;

  test::DaemonProcess warned(JOINTRIGD_PATH, dir.file("warn.db"), {"--rt-cpu", "1000"});
  EXPECT_NE(warned.log().find("cannot pin the loop to CPU 1000"), std::string::npos)
      << warned.log();
  EXPECT_EQ(warned.stop(), 0);
}

}  // namespace
}  // namespace jointrig
