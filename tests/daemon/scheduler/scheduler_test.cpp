#include "daemon/scheduler/scheduler.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <chrono>
#include <condition_variable>
#include <functional>
#include <future>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <thread>
#include <utility>
#include <vector>

#include "tests/support/temp_dir.hpp"

namespace jointrig {
namespace {

using db::Conflict;
using db::NotFound;
using S = db::ExperimentStatus;

// A runner whose behaviour each test scripts.
struct FakeRunner : ExperimentRunner {
  std::function<RunSetup(const db::ExperimentRecord&)> on_prepare =
      [](const db::ExperimentRecord&) {
        RunSetup s;
        s.run = {R"({"K_p": 2.5})", "[rig]\nname = \"default\"", "test-1.0", 1234};
        s.channels = {"tau_s_Nm", "iq_A"};
        s.period_s = 125e-6;
        return s;
      };
  std::function<ExperimentOutcome(const db::ExperimentRecord&, const RunContext&)> on_run =
      [](const db::ExperimentRecord&, const RunContext&) { return ExperimentOutcome{}; };
  std::vector<std::int64_t> ran;

  RunSetup prepare(const db::ExperimentRecord& e) override { return on_prepare(e); }
  ExperimentOutcome run(const db::ExperimentRecord& e, const RunContext& c) override {
    ran.push_back(e.id);
    return on_run(e, c);
  }
};

struct Fixture {
  db::Store store{":memory:"};
  FakeRunner runner;
  std::atomic<std::uint64_t> heartbeat{0};
  Scheduler scheduler{store, runner, nullptr, &heartbeat};
};

// An invalid request must leave the experiment and the event log exactly as they were.
template <class Error, class F>
void expect_refused(db::Store& store, std::int64_t id, F request) {
  const auto before = store.find_experiment(id);
  const auto events = store.events(1000).size();
  EXPECT_THROW(request(), Error);
  const auto after = store.find_experiment(id);
  ASSERT_EQ(before.has_value(), after.has_value());
  if (before) {
    EXPECT_EQ(before->status, after->status);
    EXPECT_EQ(before->queue_position, after->queue_position);
    EXPECT_EQ(before->message, after->message);
  }
  EXPECT_EQ(store.events(1000).size(), events);
}

TEST(Scheduler, RunsTheQueueInOrderOneAtATime) {
  Fixture fx;
  const auto a = fx.scheduler.submit("step", R"({"a": 1})", "alice");
  const auto b = fx.scheduler.submit("frf", R"({"b": 2})", "bob");
  EXPECT_TRUE(fx.scheduler.run_next());
  EXPECT_EQ(fx.store.experiment(a).status, S::completed);
  EXPECT_EQ(fx.store.experiment(b).status, S::queued);
  EXPECT_TRUE(fx.scheduler.run_next());
  EXPECT_FALSE(fx.scheduler.run_next());  // empty
  EXPECT_EQ(fx.runner.ran, (std::vector<std::int64_t>{a, b}));
  EXPECT_EQ(fx.store.experiment(b).status, S::completed);
  EXPECT_FALSE(fx.store.experiment(b).finished_at.empty());
}

// Written before it takes effect: while the runner runs, the store already says running, the run
// row exists with what prepare() designed, and nothing else is running.
TEST(Scheduler, RunningIsInTheStoreBeforeTheRunnerStarts) {
  Fixture fx;
  const auto a = fx.scheduler.submit("step", "{}", "alice");
  bool checked = false;
  fx.runner.on_run = [&](const db::ExperimentRecord& e, const RunContext& ctx) {
    const auto rec = fx.store.experiment(e.id);
    EXPECT_EQ(rec.status, S::running);
    EXPECT_FALSE(rec.started_at.empty());
    EXPECT_EQ(fx.scheduler.current(), a);
    const auto run = fx.store.run(ctx.run_id);
    EXPECT_EQ(run.experiment_id, a);
    EXPECT_EQ(run.info.gains_json, R"({"K_p": 2.5})");
    EXPECT_EQ(run.info.seed, 1234u);
    EXPECT_EQ(run.info.software_version, "test-1.0");
    EXPECT_EQ(ctx.telemetry, nullptr);  // no recorder in this fixture
    checked = true;
    return ExperimentOutcome{};
  };
  fx.scheduler.run_next();
  EXPECT_TRUE(checked);
  EXPECT_FALSE(fx.scheduler.current().has_value());
}

TEST(Scheduler, OutcomesBecomeFinalStatesWithMetricsAndTiming) {
  Fixture fx;
  const auto a = fx.scheduler.submit("step", "{}", "");
  fx.runner.on_run = [](const db::ExperimentRecord&, const RunContext&) {
    ExperimentOutcome o;
    o.kind = ExperimentOutcome::Kind::failed;
    o.message = "plan rejected by the rig";
    o.metrics_json = R"({"overshoot": 0.1})";
    o.timing = db::TimingRecord{100, 1, 2000, 3000, 4000, 5000, 600, 700, 800, 900, 0, 0, {}};
    return o;
  };
  fx.scheduler.run_next();
  const auto rec = fx.store.experiment(a);
  EXPECT_EQ(rec.status, S::failed);
  EXPECT_EQ(rec.message, "plan rejected by the rig");
  const auto run = fx.store.runs(a).at(0);
  EXPECT_EQ(fx.store.metrics(run.id), R"({"overshoot": 0.1})");
  EXPECT_EQ(fx.store.timing(run.id)->overruns, 1u);
  EXPECT_FALSE(run.finished_at.empty());
}

TEST(Scheduler, ARunnerOrPrepareExceptionFailsTheExperiment) {
  Fixture fx;
  const auto a = fx.scheduler.submit("step", "{}", "");
  const auto b = fx.scheduler.submit("step", "{}", "");
  fx.runner.on_prepare = [](const db::ExperimentRecord& e) -> RunSetup {
    if (e.id % 2 == 1) throw std::invalid_argument("plan.amplitude_Nm must be positive");
    return {};
  };
  fx.runner.on_run = [](const db::ExperimentRecord&, const RunContext&) -> ExperimentOutcome {
    throw std::runtime_error("rig lost");
  };
  fx.scheduler.run_next();
  fx.scheduler.run_next();
  const auto odd = fx.store.experiment(a % 2 == 1 ? a : b);
  const auto even = fx.store.experiment(a % 2 == 1 ? b : a);
  EXPECT_EQ(odd.status, S::failed);
  EXPECT_EQ(odd.message, "prepare: plan.amplitude_Nm must be positive");
  EXPECT_EQ(even.status, S::failed);
  EXPECT_EQ(even.message, "rig lost");
  EXPECT_EQ(fx.runner.ran, (std::vector<std::int64_t>{even.id}));  // not run when not prepared
}

TEST(Scheduler, ATripIsRecordedAndPausesTheQueue) {
  Fixture fx;
  const auto a = fx.scheduler.submit("step", "{}", "");
  const auto b = fx.scheduler.submit("step", "{}", "");
  fx.runner.on_run = [](const db::ExperimentRecord&, const RunContext&) {
    ExperimentOutcome o;
    o.kind = ExperimentOutcome::Kind::tripped;
    o.trip = db::TripRecord{0, "torsion_torque_limit", 4711, 31.5, {}};
    return o;
  };
  fx.scheduler.run_next();
  const auto rec = fx.store.experiment(a);
  EXPECT_EQ(rec.status, S::tripped);
  EXPECT_EQ(rec.message, "torsion_torque_limit");
  const auto trips = fx.store.trips(fx.store.runs(a).at(0).id);
  ASSERT_EQ(trips.size(), 1u);
  EXPECT_EQ(trips[0].tick, 4711u);
  EXPECT_TRUE(fx.scheduler.paused());
  EXPECT_FALSE(fx.scheduler.run_next());  // b waits for an operator
  EXPECT_EQ(fx.store.experiment(b).status, S::queued);
  fx.scheduler.resume();
  EXPECT_TRUE(fx.scheduler.run_next());
}

TEST(Scheduler, CancelAQueuedExperiment) {
  Fixture fx;
  const auto a = fx.scheduler.submit("step", "{}", "");
  const auto b = fx.scheduler.submit("step", "{}", "");
  fx.scheduler.cancel(a);
  EXPECT_EQ(fx.store.experiment(a).status, S::cancelled);
  EXPECT_EQ(fx.store.experiment(a).message, "cancelled by operator");
  fx.scheduler.run_next();
  EXPECT_EQ(fx.runner.ran, (std::vector<std::int64_t>{b}));
}

TEST(Scheduler, CancelOfAFinishedRunningOrUnknownExperimentIsRefused) {
  Fixture fx;
  const auto a = fx.scheduler.submit("step", "{}", "");
  fx.scheduler.run_next();
  expect_refused<Conflict>(fx.store, a, [&] { fx.scheduler.cancel(a); });
  expect_refused<NotFound>(fx.store, 999, [&] { fx.scheduler.cancel(999); });
  try {
    fx.scheduler.cancel(a);
  } catch (const Conflict& e) {
    EXPECT_EQ(std::string(e.what()),
              "experiment " + std::to_string(a) +
                  " is completed: only a queued experiment can be cancelled");
  }
  const auto b = fx.scheduler.submit("step", "{}", "");
  fx.runner.on_run = [&](const db::ExperimentRecord& e, const RunContext&) {
    expect_refused<Conflict>(fx.store, e.id, [&] { fx.scheduler.cancel(e.id); });
    return ExperimentOutcome{};
  };
  fx.scheduler.run_next();
  EXPECT_EQ(fx.store.experiment(b).status, S::completed);
}

// The abort is written (cancelled) before the runner sees the stop request; the runner's own
// result afterwards does not overwrite it.
TEST(Scheduler, AbortTheRunningExperiment) {
  Fixture fx;
  const auto a = fx.scheduler.submit("step", "{}", "");
  fx.runner.on_run = [&](const db::ExperimentRecord& e, const RunContext& ctx) {
    EXPECT_FALSE(ctx.stop.stop_requested());
    fx.scheduler.abort(e.id);  // as if from an HTTP thread
    EXPECT_TRUE(ctx.stop.stop_requested());
    EXPECT_EQ(fx.store.experiment(e.id).status, S::cancelled);
    return ExperimentOutcome{};  // "completed", too late
  };
  fx.scheduler.run_next();
  EXPECT_EQ(fx.store.experiment(a).status, S::cancelled);
  EXPECT_EQ(fx.store.experiment(a).message, "aborted by operator");
}

TEST(Scheduler, AbortOfAnExperimentThatIsNotRunningIsRefused) {
  Fixture fx;
  const auto a = fx.scheduler.submit("step", "{}", "");
  expect_refused<Conflict>(fx.store, a, [&] { fx.scheduler.abort(a); });
  expect_refused<NotFound>(fx.store, 77, [&] { fx.scheduler.abort(77); });
  fx.scheduler.run_next();
  expect_refused<Conflict>(fx.store, a, [&] { fx.scheduler.abort(a); });
}

TEST(Scheduler, MoveAQueuedExperiment) {
  Fixture fx;
  const auto a = fx.scheduler.submit("step", "{}", "");
  const auto b = fx.scheduler.submit("step", "{}", "");
  const auto c = fx.scheduler.submit("step", "{}", "");
  fx.scheduler.move(c, 0);
  auto q = fx.store.queue();
  EXPECT_EQ(q[0].id, c);
  EXPECT_EQ(q[1].id, a);
  EXPECT_EQ(q[2].id, b);
  fx.scheduler.move(c, 2);
  q = fx.store.queue();
  EXPECT_EQ(q[2].id, c);
  fx.scheduler.move(b, 0);
  fx.scheduler.run_next();
  EXPECT_EQ(fx.runner.ran.front(), b);
}

TEST(Scheduler, MoveOutOfRangeFinishedOrUnknownIsRefused) {
  Fixture fx;
  const auto a = fx.scheduler.submit("step", "{}", "");
  const auto b = fx.scheduler.submit("step", "{}", "");
  try {
    fx.scheduler.move(a, 2);
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("position"), std::string::npos);
  }
  EXPECT_EQ(fx.store.queue()[0].id, a);
  fx.scheduler.run_next();
  expect_refused<Conflict>(fx.store, a, [&] { fx.scheduler.move(a, 0); });
  expect_refused<NotFound>(fx.store, 5000, [&] { fx.scheduler.move(5000, 0); });
  EXPECT_EQ(fx.store.queue()[0].id, b);
}

TEST(Scheduler, RerunQueuesACopyOfAFinishedExperiment) {
  Fixture fx;
  const auto a = fx.scheduler.submit("frf", R"({"f_max_Hz": 200})", "alice");
  fx.scheduler.run_next();
  const auto copy = fx.scheduler.rerun(a, "bob");
  const auto rec = fx.store.experiment(copy);
  EXPECT_NE(copy, a);
  EXPECT_EQ(rec.status, S::queued);
  EXPECT_EQ(rec.type, "frf");
  EXPECT_EQ(rec.plan_json, R"({"f_max_Hz": 200})");
  EXPECT_EQ(rec.submitted_by, "bob");
  EXPECT_EQ(rec.rerun_of, a);
  expect_refused<Conflict>(fx.store, copy, [&] { fx.scheduler.rerun(copy, "x"); });
  expect_refused<NotFound>(fx.store, 31337, [&] { fx.scheduler.rerun(31337, "x"); });
}

TEST(Scheduler, PauseStopsTheQueueAndPersists) {
  db::Store store(":memory:");
  FakeRunner runner;
  std::int64_t a = 0;
  {
    Scheduler s(store, runner);
    a = s.submit("step", "{}", "");
    s.pause();
    EXPECT_TRUE(s.paused());
    EXPECT_FALSE(s.run_next());
  }
  Scheduler again(store, runner);  // a restarted daemon stays paused
  EXPECT_TRUE(again.paused());
  EXPECT_FALSE(again.run_next());
  again.resume();
  EXPECT_TRUE(again.run_next());
  EXPECT_EQ(store.experiment(a).status, S::completed);
}

// A daemon killed mid-run leaves the experiment running in the file; the next start marks it
// interrupted and keeps its samples, and the rest of the queue is untouched.
TEST(Scheduler, RestartMarksALeftoverRunningExperimentInterruptedAndKeepsItsSamples) {
  test::TempDir dir;
  const std::string path = dir.file("jointrig.db");
  std::int64_t a = 0;
  std::int64_t b = 0;
  std::int64_t run = 0;
  {
    db::Store store(path);
    a = store.add_experiment({"step", "{}", "", {}});
    b = store.add_experiment({"step", "{}", "", {}});
    run = *store.start_experiment(a, {});
    store.write_chunks({{run, "tau_s_Nm", 0, 0, 125e-6, {1.0, 2.0, 3.0}}});
  }  // "killed": never finished
  db::Store store(path);
  FakeRunner runner;
  Scheduler s(store, runner);
  EXPECT_EQ(s.recovered(), (std::vector<std::int64_t>{a}));
  const auto rec = store.experiment(a);
  EXPECT_EQ(rec.status, S::interrupted);
  EXPECT_FALSE(rec.finished_at.empty());
  EXPECT_EQ(store.chunks(run, "tau_s_Nm").at(0).data, (std::vector<double>{1.0, 2.0, 3.0}));
  EXPECT_EQ(store.experiment(b).status, S::queued);
  const auto events = store.events();
  EXPECT_TRUE(std::any_of(events.begin(), events.end(),
                          [](const auto& ev) { return ev.kind == "recovery"; }));
  // Interrupted is final: it can be re-run, not cancelled.
  EXPECT_THROW(s.cancel(a), Conflict);
  EXPECT_EQ(store.experiment(s.rerun(a, "")).rerun_of, a);
}

// After a restart that interrupted a run, nothing runs before an operator resumes: the queue is
// paused with cause "interrupted" and a reason naming the experiment, also across a further
// restart; the same after a stop that interrupted a run.
TEST(Scheduler, AnInterruptedRunPausesTheQueueUntilResumed) {
  test::TempDir dir;
  const std::string path = dir.file("jointrig.db");
  std::int64_t a = 0;
  std::int64_t b = 0;
  {
    db::Store store(path);
    a = store.add_experiment({"step", "{}", "", {}});
    b = store.add_experiment({"step", "{}", "", {}});
    (void)*store.start_experiment(a, {});
  }  // "killed"
  {
    db::Store store(path);
    FakeRunner runner;
    Scheduler s(store, runner);
    EXPECT_TRUE(s.paused());
    const auto [cause, reason] = s.paused_reason();
    EXPECT_EQ(cause, "interrupted");
    EXPECT_NE(reason.find("experiment " + std::to_string(a) + " was interrupted"),
              std::string::npos)
        << reason;
    EXPECT_FALSE(s.run_next());
    EXPECT_EQ(store.experiment(b).status, S::queued);
  }
  db::Store store(path);
  FakeRunner runner;
  Scheduler s(store, runner);
  EXPECT_TRUE(s.paused());  // the pause and its reason are stored
  EXPECT_EQ(s.paused_reason().first, "interrupted");
  s.resume();
  EXPECT_FALSE(s.paused());
  EXPECT_EQ(s.paused_reason().first, "");
  EXPECT_TRUE(s.run_next());
  EXPECT_EQ(store.experiment(b).status, S::completed);
}

TEST(Scheduler, TelemetryPushedByTheRunIsRecorded) {
  db::Store store(":memory:");
  auto queue = std::make_unique<TelemetryQueue>();
  Recorder recorder(store, *queue, {100, std::chrono::milliseconds(5)});
  FakeRunner runner;
  runner.on_run = [](const db::ExperimentRecord&, const RunContext& ctx) {
    for (std::uint64_t k = 0; k < 250; ++k) {
      TelemetryFrame f;
      f.sample = k;
      f.count = 2;
      f.values[0] = static_cast<double>(k);
      f.values[1] = -static_cast<double>(k);
      ctx.telemetry->push(f);
    }
    ExperimentOutcome o;
    o.timing = db::TimingRecord{};
    o.timing->ticks = 250;
    return o;
  };
  Scheduler s(store, runner, &recorder);
  const auto a = s.submit("step", "{}", "");
  s.run_next();
  const auto run = store.runs(a).at(0).id;
  EXPECT_EQ(store.channels(run), (std::vector<std::string>{"iq_A", "tau_s_Nm"}));
  const auto chunks = store.chunks(run, "iq_A");
  ASSERT_EQ(chunks.size(), 3u);
  EXPECT_EQ(chunks[2].first_sample, 200);
  EXPECT_EQ(chunks[2].data.back(), -249.0);
  EXPECT_FALSE(recorder.in_run());
  // The recorder's figures go with the run's timing.
  EXPECT_EQ(store.timing(run)->recorded_frames, 250u);
  EXPECT_EQ(store.timing(run)->dropped_frames, 0u);
}

// A tick that outruns the recorder drops frames; the run's record says how many.
TEST(Scheduler, FramesDroppedOnAFullTelemetryQueueAreCountedInTheRun) {
  db::Store store(":memory:");
  auto queue = std::make_unique<TelemetryQueue>();
  Recorder recorder(store, *queue, {100, std::chrono::milliseconds(5)});  // no thread: no drain
  FakeRunner runner;
  runner.on_run = [](const db::ExperimentRecord&, const RunContext& ctx) {
    for (std::uint64_t k = 0; k < kTelemetryQueueCapacity + 7; ++k) {
      TelemetryFrame f;
      f.sample = k;
      f.count = 2;  // the fake run's two channels
      (void)ctx.telemetry->push(f);
    }
    ExperimentOutcome o;
    o.timing = db::TimingRecord{};
    return o;
  };
  Scheduler s(store, runner, &recorder);
  const auto a = s.submit("step", "{}", "");
  s.run_next();
  const auto t = store.timing(store.runs(a).at(0).id);
  ASSERT_TRUE(t.has_value());
  EXPECT_EQ(t->dropped_frames, 7u);
  EXPECT_EQ(t->recorded_frames, kTelemetryQueueCapacity);
  // Samples were lost: the run is not completed, and its error says how many.
  const auto rec = store.experiment(a);
  EXPECT_EQ(rec.status, S::failed);
  EXPECT_EQ(rec.message, "7 of " + std::to_string(kTelemetryQueueCapacity + 7) +
                             " samples were not stored: 7 frames dropped on a full recorder queue");
}

// 3000 frames of two channels: three chunks of 1000 samples (8 kB a channel).
ExperimentOutcome push_frames(const RunContext& ctx) {
  for (std::uint64_t k = 0; k < 3000; ++k) {
    TelemetryFrame f;
    f.sample = k;
    f.count = 2;
    f.values[0] = static_cast<double>(k);
    (void)ctx.telemetry->push(f);
  }
  ExperimentOutcome o;
  o.metrics_json = R"({"metrics": {}})";
  o.timing = db::TimingRecord{};
  o.timing->ticks = 3000;
  return o;
}

// The disk fills during a run: the recorder cannot store a chunk, so the run must not be
// completed, and the runner can see the loss while the run is still going.
TEST(Scheduler, ARunWhoseSamplesTheStoreRefusedFailsNamingTheLoss) {
  db::Store store(":memory:");
  auto queue = std::make_unique<TelemetryQueue>();
  Recorder recorder(store, *queue, {1000, std::chrono::milliseconds(5)});
  FakeRunner runner;
  std::uint64_t seen_during_run = 0;
  runner.on_run = [&](const db::ExperimentRecord&, const RunContext& ctx) {
    // Room for the final state's few rows, not for a chunk's 8 kB blobs: "disk full".
    store.set_writer_pragma("max_page_count", store.page_count() + 2);
    ExperimentOutcome o = push_frames(ctx);
    recorder.drain();  // what the recorder's thread does
    EXPECT_NE(ctx.unstored_samples, nullptr);
    if (ctx.unstored_samples != nullptr) seen_during_run = ctx.unstored_samples->load();
    return o;
  };
  Scheduler s(store, runner, &recorder);
  const auto a = s.submit("step", "{}", "");
  s.run_next();
  EXPECT_EQ(seen_during_run, 3000u);  // before the run ended
  const auto rec = store.experiment(a);
  EXPECT_EQ(rec.status, S::failed);
  EXPECT_EQ(rec.message.rfind("3000 of 3000 samples were not stored: ", 0), 0u) << rec.message;
  EXPECT_NE(rec.message.find("database or disk is full"), std::string::npos) << rec.message;
  EXPECT_NE(rec.message.find(":memory:"), std::string::npos) << rec.message;
  EXPECT_TRUE(store.channels(store.runs(a).at(0).id).empty());
}

// The disk fills during a run and the runner stops the run for it (DaemonRunner aborts the loop
// when RunContext::unstored_samples is non-zero, and reports the aborted loop as cancelled):
// the run failed, it was not cancelled, and the message names the loss. Found by
// scripts/fault-campaign (disk-full), where it ended "cancelled: aborted".
TEST(Scheduler, ARunStoppedBecauseTheStoreLostSamplesFailsNotCancelled) {
  db::Store store(":memory:");
  auto queue = std::make_unique<TelemetryQueue>();
  Recorder recorder(store, *queue, {1000, std::chrono::milliseconds(5)});
  FakeRunner runner;
  runner.on_run = [&](const db::ExperimentRecord&, const RunContext& ctx) {
    store.set_writer_pragma("max_page_count", store.page_count() + 2);
    ExperimentOutcome o = push_frames(ctx);
    recorder.drain();
    o.kind = ExperimentOutcome::Kind::cancelled;  // what DaemonRunner reports for the stop
    o.message = "aborted";
    return o;
  };
  Scheduler s(store, runner, &recorder);
  const auto a = s.submit("step", "{}", "");
  s.run_next();
  const auto rec = store.experiment(a);
  EXPECT_EQ(rec.status, S::failed) << rec.message;
  EXPECT_EQ(rec.message.rfind("3000 of 3000 samples were not stored: ", 0), 0u) << rec.message;
  EXPECT_NE(rec.message.find("the run was stopped at the loss"), std::string::npos) << rec.message;
}

// An operator's abort of a run that also lost samples stays cancelled (the abort is stored
// first); the loss is in the run's events, not turned into a failure the operator did not see.
TEST(Scheduler, AnAbortedRunThatLostSamplesStaysCancelled) {
  db::Store store(":memory:");
  auto queue = std::make_unique<TelemetryQueue>();
  Recorder recorder(store, *queue, {1000, std::chrono::milliseconds(5)});
  FakeRunner runner;
  Scheduler* sched = nullptr;
  runner.on_run = [&](const db::ExperimentRecord& e, const RunContext& ctx) {
    sched->abort(e.id);
    store.set_writer_pragma("max_page_count", store.page_count() + 2);
    ExperimentOutcome o = push_frames(ctx);
    recorder.drain();
    o.kind = ExperimentOutcome::Kind::cancelled;
    return o;
  };
  Scheduler s(store, runner, &recorder);
  sched = &s;
  const auto a = s.submit("step", "{}", "");
  s.run_next();
  EXPECT_EQ(store.experiment(a).status, S::cancelled);
}

// A store that refuses a run's end (the disk filled between the samples and the end): before,
// the experiment stayed `running` in the store and nothing else knew how it ended. Now the end
// is kept in memory, the queue pauses with cause "store", and a retry once there is room stores
// it as it was.
TEST(Scheduler, ARunsEndThatTheStoreRefusedIsKeptAndStoredOnceThereIsRoom) {
  db::Store store(":memory:");
  FakeRunner runner;
  runner.on_run = [&](const db::ExperimentRecord&, const RunContext&) {
    ExperimentOutcome o;
    // 64 kB of metrics need new pages; the disk is full for them.
    o.metrics_json =
        R"({"metrics": {"pad": ")" + std::string(std::size_t{64} * 1024, 'x') + R"("}})";
    o.timing = db::TimingRecord{};
    o.timing->ticks = 8000;
    store.set_writer_pragma("max_page_count", store.page_count());
    return o;
  };
  Scheduler s(store, runner, nullptr);
  const auto a = s.submit("step", "{}", "alice");
  s.submit("step", "{}", "alice");
  EXPECT_TRUE(s.run_next());

  EXPECT_EQ(store.experiment(a).status, S::running);  // the file could not take the end
  const auto end = s.unstored_end(a);
  ASSERT_TRUE(end.has_value());
  EXPECT_EQ(end->status, S::completed);
  EXPECT_NE(end->error.find("full"), std::string::npos) << end->error;
  EXPECT_TRUE(s.paused());
  EXPECT_EQ(s.paused_reason().first, "store");
  EXPECT_FALSE(s.run_next());  // nothing else runs on a store that cannot keep it

  EXPECT_EQ(s.store_unstored_ends(), 1u);  // still full: kept
  EXPECT_TRUE(s.unstored_end(a).has_value());

  store.set_writer_pragma("max_page_count", 1 << 30);
  EXPECT_EQ(s.store_unstored_ends(), 0u);
  EXPECT_FALSE(s.unstored_end(a).has_value());
  EXPECT_EQ(store.experiment(a).status, S::completed);
  const auto runs = store.runs(a);
  ASSERT_EQ(runs.size(), 1u);
  EXPECT_NE(store.metrics(runs[0].id).value_or("").find("pad"), std::string::npos);
  ASSERT_TRUE(store.timing(runs[0].id).has_value());
  EXPECT_EQ(store.timing(runs[0].id)->ticks, 8000u);
  EXPECT_TRUE(s.paused());  // an operator looks before the queue goes on
}

// The e-stop's pause is in memory at once and touches no store: a database that is busy or
// full cannot delay the e-stop's answer (before, pause() wrote four rows first, 1.5-6 ms under
// the analysis flood of scripts/bench-estop). The worker stores it right after.
TEST(Scheduler, TheEstopsPauseTakesEffectBeforeItIsStored) {
  Fixture fx;
  const auto events = fx.store.events(1000).size();
  fx.scheduler.pause_now("e-stop by alice", "estop");
  EXPECT_TRUE(fx.scheduler.paused());
  EXPECT_EQ(fx.scheduler.paused_reason().first, "estop");
  EXPECT_FALSE(fx.scheduler.run_next());
  EXPECT_NE(fx.store.setting("queue.paused").value_or("false"), "true");
  EXPECT_EQ(fx.store.events(1000).size(), events);

  EXPECT_TRUE(fx.scheduler.store_deferred_pause());
  EXPECT_EQ(fx.store.setting("queue.paused").value_or(""), "true");
  EXPECT_EQ(fx.store.setting("queue.paused_cause").value_or(""), "estop");
  EXPECT_EQ(fx.store.events(1000).size(), events + 1);
  EXPECT_FALSE(fx.scheduler.store_deferred_pause());  // once
}

// A resume that comes before the worker stored the e-stop's pause wins: the stale pause is not
// written afterwards (it would pause the queue again at the next start).
TEST(Scheduler, AResumeBeforeTheDeferredPauseIsStoredDropsIt) {
  Fixture fx;
  fx.scheduler.pause_now("e-stop by alice", "estop");
  fx.scheduler.resume();
  EXPECT_FALSE(fx.scheduler.store_deferred_pause());
  EXPECT_EQ(fx.store.setting("queue.paused").value_or(""), "false");
}

// The worker stores the e-stop's pause by itself, without anything else happening.
TEST(Scheduler, TheWorkerStoresTheEstopsPause) {
  Fixture fx;
  fx.scheduler.start();
  fx.scheduler.pause_now("e-stop by alice", "estop");
  for (int i = 0; i < 500 && fx.store.setting("queue.paused").value_or("") != "true"; ++i) {
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  EXPECT_EQ(fx.store.setting("queue.paused").value_or(""), "true");
  fx.scheduler.stop();
}

// The queue in memory is the store's queue after every change that goes through the scheduler,
// and a new scheduler reads it from the store.
TEST(Scheduler, TheQueueInMemoryFollowsTheStore) {
  Fixture fx;
  const auto same = [&fx] {
    const auto state = fx.scheduler.queue_state();
    EXPECT_EQ(state.order, fx.store.queue_ids());
    EXPECT_EQ(fx.scheduler.queued(), fx.store.queue_ids().size());
  };
  const auto a = fx.scheduler.submit("step", "{}", "");
  const auto b = fx.scheduler.submit("step", "{}", "");
  const auto c = fx.scheduler.submit("step", "{}", "");
  same();
  fx.scheduler.move(c, 0);
  same();
  fx.scheduler.cancel(a);
  same();
  std::optional<std::int64_t> running_seen;
  fx.runner.on_run = [&](const db::ExperimentRecord&, const RunContext&) {
    running_seen = fx.scheduler.queue_state().running;
    return ExperimentOutcome{};
  };
  ASSERT_TRUE(fx.scheduler.run_next());
  EXPECT_EQ(running_seen, c);
  EXPECT_EQ(fx.scheduler.queue_state().running, std::nullopt);
  same();
  const auto d = fx.scheduler.rerun(c, "");
  same();
  EXPECT_EQ(fx.scheduler.queue_state().order, (std::vector<std::int64_t>{b, d}));
  const auto e = fx.scheduler.submit_with([&fx] {
    return fx.store.add_experiment({"step", "{}", "", {}});
  });
  same();
  FakeRunner other;
  const Scheduler restarted(fx.store, other);
  EXPECT_EQ(restarted.queue_state().order, (std::vector<std::int64_t>{b, d, e}));
}

// What the e-stop's answer reads of the queue (its order, its length, the running experiment)
// comes from memory: a store write that holds the queue's lock (a submit on a busy database)
// does not delay it. Before, queued() and current() took that lock and the order was read from
// the store.
TEST(Scheduler, TheQueueIsReadWhileAStoreWriteHoldsIt) {
  Fixture fx;
  const auto a = fx.scheduler.submit("step", "{}", "");
  std::mutex m;
  std::condition_variable cv;
  bool writing = false;
  bool release = false;
  std::thread submitter([&] {
    fx.scheduler.submit_with([&] {
      std::unique_lock lock(m);
      writing = true;
      cv.notify_all();
      cv.wait(lock, [&] { return release; });
      return fx.store.add_experiment({"step", "{}", "", {}});
    });
  });
  {
    std::unique_lock lock(m);
    cv.wait(lock, [&] { return writing; });
  }
  auto read = std::async(std::launch::async, [&fx] {
    return std::make_pair(fx.scheduler.queue_state(),
                          fx.scheduler.queued() + (fx.scheduler.current() ? 1000 : 0));
  });
  const bool answered = read.wait_for(std::chrono::seconds(10)) == std::future_status::ready;
  {
    const std::lock_guard lock(m);
    release = true;
  }
  cv.notify_all();
  submitter.join();
  ASSERT_TRUE(answered) << "reading the queue waited for the store write";
  const auto [state, queued] = read.get();
  EXPECT_EQ(state.order, (std::vector<std::int64_t>{a}));
  EXPECT_EQ(queued, 1u);
  EXPECT_EQ(fx.scheduler.queued(), 2u);
}

// The cap: a submit or a re-run beyond it is refused with QueueFull naming the cap and the
// configuration key, and stores nothing (no experiment, no event); a slot that frees (a cancel,
// a start) takes a submit again.
TEST(Scheduler, SubmitAndRerunBeyondTheCapAreRefusedAndStoreNothing) {
  db::Store store(":memory:");
  FakeRunner runner;
  Scheduler s(store, runner, nullptr, nullptr, 2);
  EXPECT_EQ(s.max_queued(), 2u);
  const auto a = s.submit("step", "{}", "alice");
  const auto b = s.submit("step", "{}", "alice");
  EXPECT_EQ(s.queued(), 2u);
  const auto events = store.events(1000).size();
  try {
    s.submit("step", "{}", "alice");
    ADD_FAILURE() << "no QueueFull";
  } catch (const QueueFull& e) {
    EXPECT_EQ(e.max_queued(), 2u);
    const std::string what = e.what();
    EXPECT_NE(what.find("2 experiments are queued and the cap is 2"), std::string::npos) << what;
    EXPECT_NE(what.find("[queue] max_queued"), std::string::npos) << what;
  }
  EXPECT_THROW(s.submit("step", "{}", "alice"), Conflict);  // a QueueFull is a Conflict
  EXPECT_EQ(store.experiments().size(), 2u);
  EXPECT_EQ(store.events(1000).size(), events);
  EXPECT_EQ(s.queued(), 2u);

  s.cancel(b);
  EXPECT_EQ(s.queued(), 1u);
  const auto c = s.submit("step", "{}", "alice");
  EXPECT_EQ(s.queued(), 2u);
  EXPECT_TRUE(s.run_next());  // a starts: a slot frees
  EXPECT_EQ(store.experiment(a).status, S::completed);
  EXPECT_EQ(s.queued(), 1u);
  const auto d = s.rerun(a, "bob");  // the last slot
  EXPECT_EQ(s.queued(), 2u);
  EXPECT_THROW(s.rerun(a, "bob"), QueueFull);
  EXPECT_EQ(store.experiments().size(), 4u);
  EXPECT_EQ(store.queue_ids(), (std::vector<std::int64_t>{c, d}));
}

// A database that holds more queued experiments than the cap (made with a larger one) keeps them
// all; submits are refused until the queue is below the cap.
TEST(Scheduler, AQueueAboveTheCapAtStartKeepsItsExperimentsAndRefusesSubmits) {
  db::Store store(":memory:");
  for (int i = 0; i < 3; ++i) store.add_experiment({"step", "{}", "", {}});
  FakeRunner runner;
  Scheduler s(store, runner, nullptr, nullptr, 2);
  EXPECT_EQ(s.queued(), 3u);
  EXPECT_THROW(s.submit("step", "{}", ""), QueueFull);
  EXPECT_TRUE(s.run_next());
  EXPECT_TRUE(s.run_next());
  EXPECT_EQ(s.queued(), 1u);
  EXPECT_NO_THROW(s.submit("step", "{}", ""));
  EXPECT_THROW(Scheduler(store, runner, nullptr, nullptr, 0), std::invalid_argument);
}

// Starting the next run reads the head of the queue, not the whole queue.
TEST(Scheduler, StartingARunReadsOneQueuedRowWhateverTheQueueLength) {
  db::Store store(":memory:");
  FakeRunner runner;
  Scheduler s(store, runner, nullptr, nullptr, 5000);
  const auto rows_of_a_start = [&] {
    const auto before = store.experiment_rows_read();
    EXPECT_TRUE(s.run_next());
    return store.experiment_rows_read() - before;
  };
  s.submit("step", "{}", "");
  const auto alone = rows_of_a_start();
  for (int i = 0; i < 2000; ++i) s.submit("step", "{}", "");
  EXPECT_EQ(rows_of_a_start(), alone);
  EXPECT_LE(alone, 3u);  // the head, then the started experiment again (its started_at)
}

// A run that cannot fit on the database's filesystem is refused before it starts.
TEST(Scheduler, ARunThatDoesNotFitOnTheDiskIsRefusedUnrun) {
  test::TempDir dir;
  db::Store store(dir.file("lab.db"));
  FakeRunner runner;
  const auto prepare = runner.on_prepare;
  runner.on_prepare = [&](const db::ExperimentRecord& e) {
    RunSetup setup = prepare(e);
    setup.expected_samples = std::uint64_t{1} << 55;  // 2^55 x 2 channels x 8 bytes = 512 PiB
    return setup;
  };
  Scheduler s(store, runner);
  const auto a = s.submit("step", "{}", "");
  s.run_next();
  EXPECT_TRUE(runner.ran.empty());
  const auto rec = store.experiment(a);
  EXPECT_EQ(rec.status, S::failed);
  EXPECT_NE(rec.message.find("not enough free space"), std::string::npos) << rec.message;
  EXPECT_NE(rec.message.find(dir.file("lab.db")), std::string::npos) << rec.message;

  runner.on_prepare = prepare;  // no size known: nothing to check
  const auto b = s.submit("step", "{}", "");
  s.run_next();
  EXPECT_EQ(store.experiment(b).status, S::completed);
}

// A store that refuses writes (a full disk) must not keep the queue running: a pause and a trip
// take effect in memory, whatever the store says.
TEST(Scheduler, PauseAndTripHoldTheQueueWhenTheStoreRefusesWrites) {
  Fixture fx;
  const auto a = fx.scheduler.submit("step", "{}", "");
  const auto b = fx.scheduler.submit("step", "{}", "");
  fx.runner.on_run = [&](const db::ExperimentRecord&, const RunContext&) {
    fx.store.set_writer_pragma("query_only", 1);
    ExperimentOutcome o;
    o.kind = ExperimentOutcome::Kind::tripped;
    o.trip = db::TripRecord{0, "estop", 12, 0.0, {}};
    return o;
  };
  EXPECT_NO_THROW(fx.scheduler.run_next());
  EXPECT_TRUE(fx.scheduler.paused());
  EXPECT_FALSE(fx.scheduler.current().has_value());
  EXPECT_FALSE(fx.scheduler.run_next());  // b waits
  EXPECT_EQ(fx.store.experiment(b).status, S::queued);
  EXPECT_EQ(fx.store.experiment(a).status, S::running);  // the end could not be stored

  EXPECT_NO_THROW(fx.scheduler.pause("by operator"));
  EXPECT_TRUE(fx.scheduler.paused());
  EXPECT_THROW(fx.scheduler.resume(), db::StoreError);  // a resume that is not stored is none
  EXPECT_TRUE(fx.scheduler.paused());
  fx.store.set_writer_pragma("query_only", 0);
  fx.scheduler.resume();
  EXPECT_FALSE(fx.scheduler.paused());
}

// The run's own period is stored with it, from what prepare() said.
TEST(Scheduler, ARunKeepsItsOwnSamplePeriod) {
  Fixture fx;
  const auto a = fx.scheduler.submit("step", "{}", "");
  fx.scheduler.run_next();
  EXPECT_EQ(fx.store.runs(a).at(0).info.period_s, 125e-6);
}

TEST(Scheduler, AliveBumpsTheWatchdogHeartbeat) {
  Fixture fx;
  fx.scheduler.submit("step", "{}", "");
  std::uint64_t during = 0;
  fx.runner.on_run = [&](const db::ExperimentRecord&, const RunContext& ctx) {
    const auto before = fx.heartbeat.load();
    for (int i = 0; i < 5; ++i) ctx.alive();
    during = fx.heartbeat.load() - before;
    return ExperimentOutcome{};
  };
  fx.scheduler.run_next();
  EXPECT_EQ(during, 5u);
}

// The worker thread: runs what is submitted; stop() interrupts the running experiment (written
// before the runner is told) and returns once the runner has.
TEST(Scheduler, WorkerThreadRunsTheQueueAndStopInterruptsTheRunningOne) {
  db::Store store(":memory:");
  FakeRunner runner;
  std::mutex m;
  std::condition_variable cv;
  int finished = 0;
  bool blocking_started = false;
  runner.on_run = [&](const db::ExperimentRecord& e, const RunContext& ctx) {
    if (e.type == "block") {
      std::unique_lock lock(m);
      blocking_started = true;
      cv.notify_all();
      std::stop_callback wake(ctx.stop, [&] { cv.notify_all(); });
      cv.wait(lock, [&] { return ctx.stop.stop_requested(); });
      ExperimentOutcome o;
      o.kind = ExperimentOutcome::Kind::cancelled;
      return o;
    }
    const std::lock_guard lock(m);
    ++finished;
    cv.notify_all();
    return ExperimentOutcome{};
  };
  Scheduler s(store, runner);
  s.start();
  const auto a = s.submit("step", "{}", "");
  const auto b = s.submit("step", "{}", "");
  {
    std::unique_lock lock(m);
    ASSERT_TRUE(cv.wait_for(lock, std::chrono::seconds(30), [&] { return finished == 2; }));
  }
  const auto c = s.submit("block", "{}", "");
  {
    std::unique_lock lock(m);
    ASSERT_TRUE(cv.wait_for(lock, std::chrono::seconds(30), [&] { return blocking_started; }));
  }
  s.stop();
  EXPECT_EQ(store.experiment(a).status, S::completed);
  EXPECT_EQ(store.experiment(b).status, S::completed);
  EXPECT_EQ(store.experiment(c).status, S::interrupted);
  EXPECT_EQ(store.experiment(c).message, "the daemon was stopped");
}

}  // namespace
}  // namespace jointrig
