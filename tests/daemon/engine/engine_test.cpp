// The daemon's engine as the lab runs it: DaemonRunner's one loop on its own thread, a rig made
// by the factory, the scheduler and the recorder with a store.

#include <gtest/gtest.h>

#include <algorithm>
#include <bit>
#include <boost/json.hpp>
#include <chrono>
#include <cstdlib>
#include <filesystem>
#include <functional>
#include <thread>

#include "daemon/engine/daemon_runner.hpp"
#include "daemon/engine/experiment_run.hpp"
#include "daemon/engine/recorder.hpp"
#include "daemon/plan/plan.hpp"
#include "daemon/scheduler/scheduler.hpp"
#include "db/store.hpp"
#include "rigs/profile/profile.hpp"
#include "rigs/rig_factory.hpp"
#include "tests/support/alloc_counter.hpp"
#include "tests/support/files.hpp"

namespace jointrig {
namespace {

namespace fs = std::filesystem;
using S = db::ExperimentStatus;

// What the counting rig saw, shared with the test.
struct RigLog {
  std::atomic<int> activations{0};
  std::atomic<int> deactivations{0};
  std::atomic<std::uint64_t> writes{0};
  std::atomic<std::uint64_t> nonzero_idle_writes{0};   // nonzero commands while no run
  std::atomic<std::uint64_t> max_tick_allocations{0};  // between two writes, on the loop thread
  std::atomic<bool> in_run{false};
  // At each instance's first activate(): was the loop's thread up (its real-time setup done),
  // and had the loop touched the rig (read or write) yet?
  std::atomic<int> first_activation_with_loop_up{-1};
  std::atomic<std::int64_t> touches_before_first_activation{-1};
};

// Whether this process has a thread named `name` (/proc/self/task/*/comm).
bool has_thread_named(const std::string& name) {
  for (const auto& task : fs::directory_iterator("/proc/self/task")) {
    std::string comm = test::read_file(task.path() / "comm");
    while (!comm.empty() && comm.back() == '\n') comm.pop_back();
    if (comm == name) return true;
  }
  return false;
}

// A rig of its own kind, made by the factory: the simulated rig underneath, and a log of every
// call. write() runs on the loop's thread in every tick, so the allocations it sees between two
// calls are the whole tick's, on the loop the daemon really runs.
class CountingRig final : public Rig {
 public:
  CountingRig(std::unique_ptr<Rig> inner, RigLog& log) : inner_(std::move(inner)), log_(log) {}

  [[nodiscard]] std::string_view name() const override { return "counting"; }
  void configure() override { inner_->configure(); }
  void activate() override {
    if (!activated_) {
      log_.first_activation_with_loop_up.store(has_thread_named(kRtThreadName) ? 1 : 0);
      log_.touches_before_first_activation.store(touches_.load());
      activated_ = true;
    }
    inner_->activate();
    ++log_.activations;
    have_count_ = false;
  }
  void deactivate() noexcept override {
    inner_->deactivate();
    ++log_.deactivations;
  }
  RigStatus read(Sensors& out) noexcept override {
    touches_.fetch_add(1, std::memory_order_relaxed);
    return inner_->read(out);
  }
  RigStatus write(const Actuation& c) noexcept override {
    touches_.fetch_add(1, std::memory_order_relaxed);
    const std::size_t count = test::thread_allocation_count();
    if (have_count_ && count - last_count_ > log_.max_tick_allocations.load()) {
      log_.max_tick_allocations.store(count - last_count_);
    }
    have_count_ = true;
    last_count_ = count;
    log_.writes.fetch_add(1);
    if (!log_.in_run.load() && (c.iq_ref_A != 0.0 || c.tau_d_cmd_Nm != 0.0)) {
      log_.nonzero_idle_writes.fetch_add(1);
    }
    return inner_->write(c);
  }
  [[nodiscard]] double period_s() const override { return inner_->period_s(); }
  [[nodiscard]] bool can_run_fast() const override { return inner_->can_run_fast(); }
  [[nodiscard]] const ChannelSource* channels() const override { return inner_->channels(); }
  [[nodiscard]] std::unique_ptr<RigRunState> prepare_run(
      std::span<const RigSetting> settings) const override {
    return inner_->prepare_run(settings);
  }
  void begin_run(std::unique_ptr<RigRunState>& state) noexcept override {
    inner_->begin_run(state);
  }

 private:
  std::unique_ptr<Rig> inner_;
  RigLog& log_;
  bool have_count_ = false;
  std::size_t last_count_ = 0;
  bool activated_ = false;
  std::atomic<std::int64_t> touches_{0};
};

fs::path source(const std::string& rel) {
  const char* dir = std::getenv("JOINTRIG_SOURCE_DIR");
  return fs::path(dir != nullptr ? dir : ".") / rel;
}

// Waits (bounded) for a condition that the loop's thread makes true.
bool eventually(const std::function<bool()>& done) {
  for (int i = 0; i < 10000; ++i) {
    if (done()) return true;
    std::this_thread::sleep_for(std::chrono::milliseconds(1));
  }
  return done();
}

DaemonRunner::Options fast_options(const RigProfile& profile, const std::string& kind) {
  DaemonRunner::Options o;
  o.profile = profile;
  o.software_version = "test";
  o.loop.paced = false;  // runs as fast as possible, idle ticks at the period
  o.loop.lock_memory = false;
  o.rig.kind = kind;
  o.watchdog_timeout_s = 0.0;
  return o;
}

// The daemon, in process, on a rig of `kind`.
struct Lab {
  explicit Lab(const std::string& kind, const std::string& profile_name = "default")
      : profile(load_profile(profile_name)),
        runner(fast_options(profile, kind), safety),
        recorder(store, *telemetry),
        scheduler(store, runner, &recorder, &safety.heartbeat) {
    recorder.start();
  }
  ~Lab() { recorder.stop(); }

  db::ExperimentRecord run(const std::string& plan_json) {
    const auto plan = parse_plan(plan_json);
    const auto id = scheduler.submit(std::string(to_string(plan->type)), plan_json, "test");
    EXPECT_TRUE(scheduler.run_next());
    return store.experiment(id);
  }

  RigProfile profile;
  SafetySignals safety;
  db::Store store{":memory:"};
  std::unique_ptr<TelemetryQueue> telemetry = std::make_unique<TelemetryQueue>();
  DaemonRunner runner;
  Recorder recorder;
  Scheduler scheduler;
};

RigLog& counting_rig_log() {
  static RigLog log;
  static const bool registered = [] {
    register_rig_kind("counting", [](const RigProfile& p) -> std::unique_ptr<Rig> {
      return std::make_unique<CountingRig>(make_rig(p, {"sim"}), log);
    });
    return true;
  }();
  (void)registered;
  return log;
}

TEST(Engine, AFactoryRigRunsAPlanThroughTheDaemonAndOwnsItsLifecycle) {
  RigLog& log = counting_rig_log();
  const int activations = log.activations.load();
  const int deactivations = log.deactivations.load();
  {
    Lab lab("counting");
    EXPECT_EQ(log.activations.load(), activations + 1) << "activated once, at start";
    // Idle: the loop ticks from the start, writing zero.
    const auto writes = log.writes.load();
    ASSERT_TRUE(eventually([&] { return log.writes.load() > writes + 200; }));
    EXPECT_EQ(log.nonzero_idle_writes.load(), 0u);

    log.in_run.store(true);
    const auto e = lab.run(test::read_file(source("rigs/plans/step.json")));
    log.in_run.store(false);
    EXPECT_EQ(e.status, S::completed) << e.message;
    const auto run = lab.store.runs(e.id).at(0).id;
    EXPECT_FALSE(lab.store.chunks(run, "tau_s_Nm").empty());

    // After the run the loop goes on at zero (the end-of-run ramp has ramp_time_s = 0).
    const auto after = log.writes.load();
    ASSERT_TRUE(eventually([&] { return log.writes.load() > after + 200; }));
    EXPECT_EQ(log.nonzero_idle_writes.load(), 0u);

    // An e-stop while idle trips in the tick, and the loop deactivates the rig once.
    lab.runner.estop();
    ASSERT_TRUE(eventually([&] { return lab.safety.trip().reason == TripReason::estop; }));
    ASSERT_TRUE(eventually([&] { return log.deactivations.load() == deactivations + 1; }));
    EXPECT_EQ(lab.runner.supervisor_json().at("reason").as_string(), "estop");
    const auto tripped_ticks = lab.runner.loop().ticks();
    ASSERT_TRUE(eventually([&] { return lab.runner.loop().ticks() > tripped_ticks + 100; }));
    EXPECT_EQ(log.deactivations.load(), deactivations + 1) << "once per trip";
    // A run refused while tripped, and the reset that re-activates the rig.
    EXPECT_THROW(lab.runner.prepare(lab.store.experiment(e.id)), std::runtime_error);
    lab.runner.reset();
    EXPECT_EQ(log.activations.load(), activations + 2);
    EXPECT_FALSE(lab.runner.tripped());
    EXPECT_EQ(lab.runner.loop().state(), RtLoop::State::idle);

    // Not one tick allocated: running, idle, tripping and after the reset.
    EXPECT_EQ(log.max_tick_allocations.load(), 0u);
  }
  EXPECT_EQ(log.deactivations.load(), deactivations + 2) << "and once more at stop";
}

// The rig is enabled after the loop's thread is up and before the loop first touches it, so that
// the first tick follows the enabling within a period. Before, activate() ran first and the
// thread's real-time setup (mlockall, SCHED_FIFO) after: under load the gap outlasted the CAN
// drives' 50 ms heartbeat consumer time, and the idle emulated CAN rig tripped rig_fault at its
// second tick in about 1 of 4 starts.
TEST(Engine, TheRigIsEnabledOnceTheLoopsThreadIsUpAndBeforeTheLoopTouchesIt) {
  RigLog& log = counting_rig_log();
  Lab lab("counting");
  EXPECT_EQ(log.first_activation_with_loop_up.load(), 1);
  EXPECT_EQ(log.touches_before_first_activation.load(), 0);
  EXPECT_EQ(lab.runner.loop().state(), RtLoop::State::idle);
  const auto writes = log.writes.load();
  ASSERT_TRUE(eventually([&] { return log.writes.load() > writes + 10; })) << "it ticks";
}

// A rig with a bus of its own (the simulated rig underneath): every period it "sends" 3 frames
// (write()) and "receives" 4 (read()); while `drop` is above zero, the feedback of a tick with a
// nonzero command (inside a run) is counted missing, 4 frames, and the sample is delivered all
// the same (no stale read, no trip): the case of a run that looks clean but lost frames.
struct FakeBus {
  std::atomic<std::uint64_t> periods{0}, complete{0}, sent{0}, received{0}, missing{0};
  std::atomic<int> drop{0};
  std::atomic<int> peak_resets{0};
  std::atomic<bool> nonzero{false};  // the last write()'s command
};

class FakeBusRig final : public Rig {
 public:
  FakeBusRig(std::unique_ptr<Rig> inner, FakeBus& bus) : inner_(std::move(inner)), bus_(bus) {}
  [[nodiscard]] std::string_view name() const override { return "fakebus"; }
  void configure() override { inner_->configure(); }
  void activate() override { inner_->activate(); }
  void deactivate() noexcept override { inner_->deactivate(); }
  RigStatus read(Sensors& out) noexcept override {
    bus_.periods.fetch_add(1, std::memory_order_relaxed);
    if (bus_.nonzero.load(std::memory_order_relaxed) && bus_.drop.load() > 0) {
      bus_.drop.fetch_sub(1);
      bus_.missing.fetch_add(4, std::memory_order_relaxed);
    } else {
      bus_.complete.fetch_add(1, std::memory_order_relaxed);
      bus_.received.fetch_add(4, std::memory_order_relaxed);
    }
    return inner_->read(out);
  }
  RigStatus write(const Actuation& c) noexcept override {
    bus_.sent.fetch_add(3, std::memory_order_relaxed);
    bus_.nonzero.store(c.iq_ref_A != 0.0 || c.tau_d_cmd_Nm != 0.0, std::memory_order_relaxed);
    return inner_->write(c);
  }
  [[nodiscard]] double period_s() const override { return inner_->period_s(); }
  [[nodiscard]] bool can_run_fast() const override { return inner_->can_run_fast(); }
  [[nodiscard]] const ChannelSource* channels() const override { return inner_->channels(); }
  [[nodiscard]] std::unique_ptr<RigRunState> prepare_run(
      std::span<const RigSetting> settings) const override {
    return inner_->prepare_run(settings);
  }
  void begin_run(std::unique_ptr<RigRunState>& state) noexcept override {
    inner_->begin_run(state);
  }
  bool bus_health(RigBusHealth& out) const noexcept override {
    out.periods = bus_.periods.load();
    out.complete_periods = bus_.complete.load();
    out.frames_sent = bus_.sent.load();
    out.frames_received = bus_.received.load();
    out.missing_frames = bus_.missing.load();
    out.bus_state = "error_active";
    out.worst_bus_state = "error_active";
    out.bus_load = 0.25;
    out.bitrate_bit_s = 1e6;
    return true;
  }
  void reset_bus_health_peaks() noexcept override { bus_.peak_resets.fetch_add(1); }

 private:
  std::unique_ptr<Rig> inner_;
  FakeBus& bus_;
};

FakeBus& fake_bus() {
  static FakeBus bus;
  static const bool registered = [] {
    register_rig_kind("fakebus", [](const RigProfile& p) -> std::unique_ptr<Rig> {
      return std::make_unique<FakeBusRig>(make_rig(p, {"sim"}), bus);
    });
    return true;
  }();
  (void)registered;
  return bus;
}

// The engine takes a rig's bus counters at a run's start and end (off the tick) and stores the
// difference with the run's timing; a run that lost feedback frames completes (the supervisor
// did not trip) but its result carries a bus_degraded warning naming the count. /rig shows the
// last run's and, live, the counters since the start.
TEST(Engine, ARunsBusHealthIsStoredAndLostFramesWarn) {
  FakeBus& bus = fake_bus();
  Lab lab("fakebus");
  const std::string plan = test::read_file(source("rigs/plans/step.json"));
  const auto bus_warnings = [&](std::int64_t run) {
    const auto doc = boost::json::parse(lab.store.metrics(run).value_or("{}")).as_object();
    std::vector<boost::json::object> out;
    for (const auto& w : doc.at("warnings").as_array()) {
      if (w.at("code") == "bus_degraded") out.push_back(w.as_object());
    }
    return out;
  };

  // A clean bus.
  const int resets = bus.peak_resets.load();
  const auto clean = lab.run(plan);
  EXPECT_EQ(clean.status, S::completed) << clean.message;
  EXPECT_EQ(bus.peak_resets.load(), resets + 1) << "the maxima restart at the run's start";
  const auto run = lab.store.runs(clean.id).at(0).id;
  const auto t = lab.store.timing(run);
  ASSERT_TRUE(t.has_value() && t->rig_health.has_value());
  const db::RigHealthRecord& h = *t->rig_health;
  EXPECT_GE(h.periods, t->ticks);  // the run's ticks and the few idle ones around them
  EXPECT_LE(h.periods, t->ticks + 1000);
  // The loop runs on while the engine reads: a window's edge may fall inside a read(), between
  // its counters (one period).
  const auto near = [](std::uint64_t a, std::uint64_t b, std::uint64_t tol) {
    return (a > b ? a - b : b - a) <= tol;
  };
  EXPECT_TRUE(near(h.complete_periods, h.periods, 1)) << h.complete_periods << " " << h.periods;
  EXPECT_EQ(h.missing_frames, 0u);
  // Over the window only, not since the start: 3 sent and 4 received a period, within a period
  // or two at the edges.
  EXPECT_TRUE(near(h.frames_sent, 3 * h.periods, 6)) << h.frames_sent << " " << h.periods;
  EXPECT_TRUE(near(h.frames_received, 4 * h.periods, 8)) << h.frames_received << " " << h.periods;
  EXPECT_LT(h.frames_sent, bus.sent.load());
  EXPECT_EQ(h.bus_load, 0.25);
  EXPECT_EQ(h.bus_state_end, "error_active");
  EXPECT_TRUE(bus_warnings(run).empty());

  // Five periods' feedback lost inside the run: 20 frames, completed, and a warning.
  bus.drop.store(5);
  const auto lossy = lab.run(plan);
  EXPECT_EQ(bus.drop.load(), 0);
  EXPECT_EQ(lossy.status, S::completed) << "a warning, not a failure: " << lossy.message;
  const auto lossy_run = lab.store.runs(lossy.id).at(0).id;
  const auto lt = lab.store.timing(lossy_run);
  ASSERT_TRUE(lt.has_value() && lt->rig_health.has_value());
  EXPECT_EQ(lt->rig_health->missing_frames, 20u);
  EXPECT_TRUE(near(lt->rig_health->complete_periods + 5, lt->rig_health->periods, 1))
      << lt->rig_health->complete_periods << " " << lt->rig_health->periods;
  const auto w = bus_warnings(lossy_run);
  ASSERT_EQ(w.size(), 1u) << lab.store.metrics(lossy_run).value_or("");
  EXPECT_EQ(w[0].at("missing_frames").to_number<std::uint64_t>(), 20u);
  const std::string text(w[0].at("message").as_string());
  EXPECT_NE(text.find("20 missing and 0 late feedback frames"), std::string::npos) << text;
  const auto doc = boost::json::parse(lab.store.metrics(lossy_run).value_or("{}"));
  EXPECT_TRUE(doc.at("verdict").at("passed").as_bool()) << doc.at("verdict");

  const auto rig = lab.runner.rig_json();
  const auto& last = rig.at("timing").at("last_run").at("rig_health");
  EXPECT_EQ(last.at("missing_frames").to_number<std::uint64_t>(), 20u) << last;
  const auto& since = rig.at("timing").at("since_start").at("rig_health");
  EXPECT_GE(since.at("missing_frames").to_number<std::uint64_t>(), 20u) << since;
  EXPECT_GE(since.at("frames_sent").to_number<std::uint64_t>(),
            h.frames_sent + lt->rig_health->frames_sent);
  EXPECT_TRUE(since.at("rx_error_counter_max").is_null()) << since;
}

// The daemon's stored samples of every example plan equal `jointrig run`'s, bit for bit.
class SameSamples : public ::testing::TestWithParam<std::string> {};

TEST_P(SameSamples, TheDaemonStoresTheSamplesJointrigRunRecords) {
  const std::string text = test::read_file(source("rigs/plans/" + GetParam() + ".json"));
  const auto plan = parse_plan(text);
  const RigProfile profile = load_profile("default");
  check_plan(*plan, profile);
  const ExperimentResult offline = run_experiment(*plan, profile);

  Lab lab("sim");
  const auto e = lab.run(text);
  const auto runs = lab.store.runs(e.id);
  ASSERT_EQ(runs.size(), 1u);
  const auto& names = offline.runs.front().recording.names();
  auto stored_names = lab.store.channels(runs[0].id);
  auto offline_names = names;
  std::sort(stored_names.begin(), stored_names.end());
  std::sort(offline_names.begin(), offline_names.end());
  EXPECT_EQ(stored_names, offline_names);
  // One verdict in both: a trip (ke_sweep_rrc's 5.5 K_en point on the ideal rig) is `tripped`,
  // any other reason `failed`.
  EXPECT_EQ(e.status, offline.trip ? S::tripped : (offline.failed ? S::failed : S::completed))
      << e.message;
  std::size_t offline_rows = 0;
  for (const auto& r : offline.runs) offline_rows += r.recording.rows();
  for (const auto& name : names) {
    std::vector<double> stored;
    for (const auto& c : lab.store.chunks(runs[0].id, name)) {
      ASSERT_EQ(c.first_sample, static_cast<std::int64_t>(stored.size())) << name;
      stored.insert(stored.end(), c.data.begin(), c.data.end());
    }
    ASSERT_EQ(stored.size(), offline_rows) << name;
    std::size_t i = 0;
    for (const auto& r : offline.runs) {
      for (const double v : r.recording.channel(name)) {
        ASSERT_EQ(std::bit_cast<std::uint64_t>(stored[i]), std::bit_cast<std::uint64_t>(v))
            << name << " sample " << i << ": " << stored[i] << " != " << v;
        ++i;
      }
    }
  }
}

INSTANTIATE_TEST_SUITE_P(ExamplePlans, SameSamples,
                         ::testing::Values("step", "backdrive", "frf", "contact", "ke_sweep",
                                           "ke_sweep_rrc"));

}  // namespace
}  // namespace jointrig
