// The LabService's store-facing paths: samples read a chunk at a time with the run's own
// period, an e-stop that a failing store cannot delay or undo, and the queue's cap and a
// submit's cost.

#include "daemon/service/lab_service.hpp"

#include <gtest/gtest.h>

#include <boost/json.hpp>
#include <cmath>

#include "daemon/access/token_store.hpp"
#include "rigs/profile/profile.hpp"
#include "web/api_error.hpp"
#include "web/json_text.hpp"

namespace jointrig {
namespace {

// A LabService over an in-memory store and a DaemonRunner on the default profile (its loop not
// started), whose queue is capped at `max_queued`, recording what it broadcasts.
struct Fixture {
  explicit Fixture(std::size_t max_queued = Scheduler::kDefaultMaxQueued)
      : scheduler{store, runner, nullptr, nullptr, max_queued} {}
  db::Store store{":memory:"};
  RigProfile profile = load_profile("default");
  SafetySignals safety;
  DaemonRunner runner{[this] {
                        DaemonRunner::Options o;
                        o.profile = profile;
                        o.loop = LoopConfig{profile.period_s, false, 80, -1, false};
                        o.software_version = "test";
                        return o;
                      }(),
                      safety};
  Scheduler scheduler;
  TokenStore auth{store};
  std::vector<std::string> published;
  LabService lab{store, scheduler, runner,
                 auth,  "test",    [this](const std::string& m) { published.push_back(m); }};
};

// An experiment run at `period_s` with channels a (= sample index) and b (= -index), stored as
// chunks 0..3 and 8..11 (frames 4..7 were lost).
std::int64_t stored_run(db::Store& store, double period_s) {
  const auto e = store.add_experiment({"step", "{}", "", {}});
  const auto run = *store.start_experiment(e, {"{}", "", "test", 1, period_s});
  std::vector<db::SampleChunk> batch;
  for (const std::int64_t first : {0, 8}) {
    std::vector<double> a, b;
    for (std::int64_t i = first; i < first + 4; ++i) {
      a.push_back(static_cast<double>(i));
      b.push_back(-static_cast<double>(i));
    }
    const std::int64_t k = first / 8;
    batch.push_back({run, "a", k, first, period_s, a});
    batch.push_back({run, "b", k, first, period_s, b});
  }
  store.write_chunks(batch);
  store.transition(e, db::ExperimentStatus::running, db::ExperimentStatus::completed);
  return e;
}

// A run recorded at another period than the daemon's profile now has keeps its own.
TEST(LabService, SamplesOfAStoredRunCarryTheRunsOwnPeriod) {
  Fixture fx;
  const double period_s = 4.0 * fx.profile.period_s;
  const auto e = stored_run(fx.store, period_s);
  EXPECT_EQ(fx.lab.samples(e, {}).period_s, period_s);
  const auto doc = fx.lab.get(e).as_object();
  EXPECT_EQ(doc.at("run").at("period_s").as_double(), period_s);
}

TEST(LabService, SamplesFillGapsWithNanAndHonourWindowAndDecimation) {
  Fixture fx;
  const auto e = stored_run(fx.store, 1e-3);
  web::SampleQuery all;
  const web::SampleSet s = fx.lab.samples(e, all);
  ASSERT_EQ(s.channels, (std::vector<std::string>{"a", "b"}));
  ASSERT_EQ(s.columns.at(0).size(), 12u);
  for (std::size_t i = 0; i < 12; ++i) {
    if (i >= 4 && i < 8) {
      EXPECT_TRUE(std::isnan(s.columns[0][i])) << i;
    } else {
      EXPECT_EQ(s.columns[0][i], static_cast<double>(i));
      EXPECT_EQ(s.columns[1][i], -static_cast<double>(i));
    }
  }
  web::SampleQuery window;
  window.channels = {"b"};
  window.t0_s = 2e-3;
  window.t1_s = 9e-3;
  window.decimate = 3;
  const web::SampleSet w = fx.lab.samples(e, window);
  EXPECT_EQ(w.first_index, 2u);
  ASSERT_EQ(w.columns.size(), 1u);
  ASSERT_EQ(w.columns[0].size(), 3u);  // samples 2, 5 (lost), 8
  EXPECT_EQ(w.columns[0][0], -2.0);
  EXPECT_TRUE(std::isnan(w.columns[0][1]));
  EXPECT_EQ(w.columns[0][2], -8.0);
}

// A full disk must not turn an e-stop into a 500: the trip and the pause are in memory before
// anything is written.
TEST(LabService, EstopTripsAndPausesWhenTheStoreRefusesWrites) {
  Fixture fx;
  fx.store.set_writer_pragma("query_only", 1);
  EXPECT_NO_THROW(fx.lab.estop("alice"));
  EXPECT_TRUE(fx.runner.tripped());
  EXPECT_TRUE(fx.scheduler.paused());
  EXPECT_TRUE(fx.lab.queue().at("paused").as_bool());
}

// The e-stop's answer waits for no store write: the queue is paused in memory when it returns,
// and the pause reaches the store only through the scheduler's worker afterwards.
TEST(LabService, EstopAnswersBeforeThePauseIsStored) {
  Fixture fx;
  const auto answer = fx.lab.estop("alice");
  EXPECT_TRUE(answer.at("queue").at("paused").as_bool());
  EXPECT_EQ(answer.at("queue").at("paused_cause").as_string(), "estop");
  EXPECT_NE(fx.store.setting("queue.paused").value_or("false"), "true");
  EXPECT_TRUE(fx.scheduler.store_deferred_pause());
  EXPECT_EQ(fx.store.setting("queue.paused").value_or(""), "true");
}

// A runner that ends every run completed, and fills the disk before the end is stored.
struct FillingRunner : ExperimentRunner {
  db::Store* store = nullptr;
  RunSetup prepare(const db::ExperimentRecord&) override {
    RunSetup s;
    s.run = {"{}", "", "test", 1, 125e-6};
    s.period_s = 125e-6;
    return s;
  }
  ExperimentOutcome run(const db::ExperimentRecord&, const RunContext&) override {
    ExperimentOutcome o;
    o.metrics_json =
        R"({"metrics": {"pad": ")" + std::string(std::size_t{64} * 1024, 'x') + R"("}})";
    store->set_writer_pragma("max_page_count", store->page_count());
    return o;
  }
};

// A run whose end the store refused is not shown `running` (before, it was, until the next
// start): the API says it failed, why, and how it ended in memory; once stored, it is what it
// was.
TEST(LabService, ARunWhoseEndIsNotStoredShowsFailedWithTheStoresError) {
  db::Store store{":memory:"};
  RigProfile profile = load_profile("default");
  SafetySignals safety;
  DaemonRunner::Options o;
  o.profile = profile;
  o.loop = LoopConfig{profile.period_s, false, 80, -1, false};
  o.software_version = "test";
  DaemonRunner runner{o, safety};
  FillingRunner filling;
  filling.store = &store;
  Scheduler scheduler{store, filling, nullptr};
  TokenStore auth{store};
  LabService lab{store, scheduler, runner, auth, "test", [](const std::string&) {}};

  const auto id = scheduler.submit("step", "{}", "alice");
  ASSERT_TRUE(scheduler.run_next());
  ASSERT_EQ(store.experiment(id).status, db::ExperimentStatus::running);
  const auto shown = lab.get(id);
  EXPECT_EQ(shown.at("status").as_string(), "failed");
  const std::string message(shown.at("message").as_string());
  EXPECT_NE(message.find("not stored"), std::string::npos) << message;
  EXPECT_NE(message.find("full"), std::string::npos) << message;
  EXPECT_NE(message.find("It ended completed"), std::string::npos) << message;
  EXPECT_FALSE(shown.at("verdict").at("passed").as_bool());
  const auto listed = lab.list({}).at("items").as_array();
  ASSERT_EQ(listed.size(), 1u);
  EXPECT_EQ(listed[0].at("status").as_string(), "failed");

  store.set_writer_pragma("max_page_count", 1 << 30);
  EXPECT_EQ(scheduler.store_unstored_ends(), 0u);
  EXPECT_EQ(lab.get(id).at("status").as_string(), "completed");
}

const boost::json::value& step_plan() {
  static const boost::json::value plan = boost::json::parse(
      R"({"type": "step", "name": "cap", "controller": {"type": "ttc_mnc"},
          "rig": {"environment": {"mode": "none"}}, "duration_s": 0.05,
          "reference": {"type": "step", "amplitude": 1.0, "start_s": 0.01}})");
  return plan;
}

// At the cap a submit is 409 queue_full naming the cap and its key, and nothing is half-applied:
// no experiment, no event, no broadcast. A re-run is held to the same cap.
TEST(LabService, SubmitAtTheCapIs409QueueFullAndChangesNothing) {
  Fixture fx(2);
  const auto first = fx.lab.submit(step_plan(), "alice").at("id").as_int64();
  fx.lab.submit(step_plan(), "alice");
  const auto experiments = fx.store.experiments().size();
  const auto events = fx.store.events(1000).size();
  const auto broadcasts = fx.published.size();
  const auto revision = fx.store.revision();
  try {
    fx.lab.submit(step_plan(), "alice");
    ADD_FAILURE() << "no 409";
  } catch (const web::ApiError& e) {
    EXPECT_EQ(e.status, 409u);
    EXPECT_EQ(e.code, "queue_full");
    const std::string what = e.what();
    EXPECT_NE(what.find("the cap is 2"), std::string::npos) << what;
    EXPECT_NE(what.find("[queue] max_queued"), std::string::npos) << what;
  }
  EXPECT_EQ(fx.store.experiments().size(), experiments);
  EXPECT_EQ(fx.store.events(1000).size(), events);
  EXPECT_EQ(fx.published.size(), broadcasts);
  EXPECT_EQ(fx.store.revision(), revision);
  const auto q = fx.lab.queue().as_object();
  EXPECT_EQ(q.at("length").to_number<std::int64_t>(), 2);
  EXPECT_EQ(q.at("max_queued").to_number<std::int64_t>(), 2);
  EXPECT_EQ(q.at("order").as_array().size(), 2u);

  fx.lab.cancel(first, "alice");        // final now, and a slot frees
  fx.lab.submit(step_plan(), "alice");  // the freed slot
  try {
    fx.lab.rerun(first, "alice");
    ADD_FAILURE() << "no 409";
  } catch (const web::ApiError& e) {
    EXPECT_EQ(e.code, "queue_full");
  }
  EXPECT_EQ(fx.store.experiments().size(), experiments + 1);
}

struct SubmitCost {
  std::uint64_t rows_read = 0;  ///< experiment rows read from the store
  std::size_t broadcast_bytes = 0;
  std::size_t answer_bytes = 0;
};

SubmitCost submit_cost(Fixture& fx) {
  const auto rows = fx.store.experiment_rows_read();
  const auto messages = fx.published.size();
  const auto answer = json_text(fx.lab.submit(step_plan(), "alice"));
  SubmitCost c;
  c.rows_read = fx.store.experiment_rows_read() - rows;
  for (std::size_t i = messages; i < fx.published.size(); ++i) {
    c.broadcast_bytes += fx.published[i].size();
  }
  c.answer_bytes = answer.size();
  return c;
}

// A submit's work does not grow with the queue: the same experiment rows read and the same
// broadcast (the queue's summary, no order) at length 0 and at length 3000. Counted, not timed.
// Before the summary, each submit read and broadcast the whole queue (5394 queued: 41 submits/s).
TEST(LabService, ASubmitsWorkIsIndependentOfTheQueueLength) {
  Fixture fx(5000);
  const SubmitCost empty = submit_cost(fx);
  for (int i = 0; i < 3000; ++i) fx.scheduler.submit("step", "{}", "alice");
  const SubmitCost full = submit_cost(fx);
  EXPECT_EQ(full.rows_read, empty.rows_read);
  EXPECT_LE(empty.rows_read, 1u);
  // The ids and the length have more digits now: a few bytes, never a queue's worth.
  EXPECT_LE(full.broadcast_bytes, empty.broadcast_bytes + 8);
  EXPECT_LE(full.answer_bytes, empty.answer_bytes + 8);
  const auto message = boost::json::parse(fx.published.back()).as_object();
  EXPECT_EQ(std::string(message.at("type").as_string()), "queue");
  EXPECT_EQ(std::string(message.at("event").as_string()), "submitted");
  const auto& q = message.at("queue").as_object();
  EXPECT_FALSE(q.contains("order"));
  EXPECT_EQ(q.at("length").to_number<std::int64_t>(), 3002);
  EXPECT_EQ(q.at("max_queued").to_number<std::int64_t>(), 5000);
}

}  // namespace
}  // namespace jointrig
