// The daemon's engine as the lab runs it: DaemonRunner's one loop on its own thread, a rig made
// by the factory, the scheduler and the recorder with a store.

#include <gtest/gtest.h>

#include <algorithm>
#include <bit>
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
