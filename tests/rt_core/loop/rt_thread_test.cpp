#include "rt_core/loop/rt_thread.hpp"

#include <gtest/gtest.h>
#include <pthread.h>
#include <sched.h>
#include <sys/wait.h>
#include <unistd.h>

#include <array>
#include <cstdlib>
#include <thread>

#include "tests/support/alloc_counter.hpp"

namespace jointrig {
namespace {

constexpr std::int64_t kMs = 1'000'000;
constexpr std::int64_t kUs = 1'000;

// A clock that moves only when told: sleep_until() jumps to the deadline (plus an injected
// wake-up latency), and the tick advances it by its compute time.
struct FakeClock {
  static constexpr std::size_t kMax = 64;
  std::int64_t now = 5 * kMs;  // an arbitrary start
  std::array<std::int64_t, kMax> latency_ns{};
  std::array<std::int64_t, kMax> sleeps{};
  std::size_t sleep_count = 0;

  std::int64_t now_ns() noexcept { return now; }
  void sleep_until(std::int64_t deadline) noexcept {
    const std::int64_t late = sleep_count < kMax ? latency_ns[sleep_count] : 0;
    if (sleep_count < kMax) sleeps[sleep_count] = deadline;
    ++sleep_count;
    if (deadline > now) now = deadline;
    now += late;
  }
};

struct ScriptedTick {
  FakeClock& clock;
  std::array<std::int64_t, FakeClock::kMax> compute_ns{};
  std::array<TickInfo, FakeClock::kMax> seen{};
  std::uint64_t last_tick = 0;  // the tick returns false after this one

  bool operator()(const TickInfo& info) noexcept {
    if (info.tick < FakeClock::kMax) seen[info.tick] = info;
    clock.now += info.tick < FakeClock::kMax ? compute_ns[info.tick] : 0;
    return info.tick < last_tick;
  }
};

LoopConfig paced_ms() {
  LoopConfig c;
  c.period_s = 1e-3;
  c.paced = true;
  return c;
}

TEST(RunLoop, SleepsToAbsoluteDeadlinesAndRecordsLatencyAndCompute) {
  FakeClock clock;
  clock.latency_ns.fill(3 * kUs);
  ScriptedTick tick{clock};
  tick.compute_ns.fill(10 * kUs);
  tick.last_tick = 4;
  TimingStats stats;
  std::atomic<bool> stop{false};
  const std::int64_t start = clock.now;

  EXPECT_EQ(run_loop(clock, paced_ms(), tick, stats, stop), 5u);
  ASSERT_EQ(clock.sleep_count, 5u);
  for (std::size_t k = 0; k < 5; ++k) {
    // Deadlines do not drift with latency or compute time: start + (k + 1) T exactly.
    EXPECT_EQ(clock.sleeps[k], start + static_cast<std::int64_t>(k + 1) * kMs) << k;
    EXPECT_EQ(tick.seen[k].deadline_ns, clock.sleeps[k]);
    EXPECT_EQ(tick.seen[k].wake_ns - tick.seen[k].deadline_ns, 3 * kUs);
    EXPECT_EQ(tick.seen[k].tick, k);
  }
  const TimingReport r = stats.report();
  EXPECT_EQ(r.total.ticks, 5u);
  EXPECT_EQ(r.total.overruns, 0u);
  EXPECT_EQ(r.total.wake_latency.max_ns, 3 * kUs);
  EXPECT_EQ(r.total.wake_latency.p50_ns, 3 * kUs);
  EXPECT_EQ(r.total.compute.max_ns, 10 * kUs);
}

// Tick 2 computes for 2.5 periods: one overrun, and the next deadline is its end plus one
// period, not the missed deadlines run back to back.
TEST(RunLoop, OverrunIsCountedAndTheScheduleReanchored) {
  FakeClock clock;
  ScriptedTick tick{clock};
  tick.compute_ns.fill(100 * kUs);
  tick.compute_ns[2] = 2500 * kUs;
  tick.last_tick = 5;
  TimingStats stats;
  std::atomic<bool> stop{false};
  const std::int64_t t0 = clock.now;

  run_loop(clock, paced_ms(), tick, stats, stop);
  ASSERT_EQ(clock.sleep_count, 6u);
  EXPECT_EQ(clock.sleeps[0], t0 + 1 * kMs);
  EXPECT_EQ(clock.sleeps[1], t0 + 2 * kMs);
  EXPECT_EQ(clock.sleeps[2], t0 + 3 * kMs);
  const std::int64_t end2 = t0 + 3 * kMs + 2500 * kUs;
  EXPECT_EQ(clock.sleeps[3], end2 + 1 * kMs);
  EXPECT_EQ(clock.sleeps[4], end2 + 2 * kMs);
  EXPECT_EQ(clock.sleeps[5], end2 + 3 * kMs);
  EXPECT_EQ(stats.overruns(), 1u);
  EXPECT_EQ(stats.report().total.wake_latency.max_ns, 0);  // no late wake-up after re-anchoring
}

// A wake-up 1.5 periods late also overruns (the tick ends after the next deadline).
TEST(RunLoop, LateWakeUpOverrunsAndReanchors) {
  FakeClock clock;
  clock.latency_ns[1] = 1500 * kUs;
  ScriptedTick tick{clock};
  tick.compute_ns.fill(100 * kUs);
  tick.last_tick = 3;
  TimingStats stats;
  std::atomic<bool> stop{false};
  const std::int64_t t0 = clock.now;

  run_loop(clock, paced_ms(), tick, stats, stop);
  const std::int64_t end1 = t0 + 2 * kMs + 1500 * kUs + 100 * kUs;
  EXPECT_EQ(clock.sleeps[2], end1 + 1 * kMs);
  EXPECT_EQ(stats.overruns(), 1u);
  EXPECT_EQ(stats.report().total.wake_latency.max_ns, 1500 * kUs);
}

// Compute exactly up to the next deadline is not an overrun.
TEST(RunLoop, EndingExactlyAtTheNextDeadlineIsNoOverrun) {
  FakeClock clock;
  ScriptedTick tick{clock};
  tick.compute_ns.fill(1 * kMs);
  tick.last_tick = 3;
  TimingStats stats;
  std::atomic<bool> stop{false};
  const std::int64_t t0 = clock.now;
  run_loop(clock, paced_ms(), tick, stats, stop);
  EXPECT_EQ(stats.overruns(), 0u);
  EXPECT_EQ(clock.sleeps[3], t0 + 4 * kMs);
}

TEST(RunLoop, FastModeNeverSleepsAndRecordsComputeOnly) {
  FakeClock clock;
  ScriptedTick tick{clock};
  tick.compute_ns.fill(7 * kUs);
  tick.last_tick = 9;
  TimingStats stats;
  std::atomic<bool> stop{false};
  LoopConfig c = paced_ms();
  c.paced = false;
  EXPECT_EQ(run_loop(clock, c, tick, stats, stop), 10u);
  EXPECT_EQ(clock.sleep_count, 0u);
  const TimingReport r = stats.report();
  EXPECT_EQ(r.total.ticks, 10u);
  EXPECT_EQ(r.total.wake_latency.count, 0u);
  EXPECT_EQ(r.total.compute.max_ns, 7 * kUs);
  EXPECT_EQ(r.total.overruns, 0u);
}

// A fast loop hurries only while the tick says go: an idle tick (wait) paces the next one, one
// period after its own wake-up, so an idle fast loop does not spin.
TEST(RunLoop, FastModeWaitsForTheDeadlineAfterAnIdleTick) {
  FakeClock clock;
  struct {
    FakeClock& clock;
    TickNext operator()(const TickInfo& info) noexcept {
      clock.now += 10 * kUs;
      if (info.tick == 5) return TickNext::stop;
      return info.tick == 1 || info.tick == 2 ? TickNext::wait : TickNext::go;
    }
  } tick{clock};
  TimingStats stats;
  std::atomic<bool> stop{false};
  LoopConfig c = paced_ms();
  c.paced = false;
  const std::int64_t start = clock.now;
  EXPECT_EQ(run_loop(clock, c, tick, stats, stop), 6u);
  // Ticks 2 and 3 follow a waiting tick: each sleeps to 1 ms after the previous wake-up.
  ASSERT_EQ(clock.sleep_count, 2u);
  EXPECT_EQ(clock.sleeps[0], start + 10 * kUs + 1 * kMs);
  EXPECT_EQ(clock.sleeps[1], clock.sleeps[0] + 1 * kMs);
}

TEST(RunLoop, StopFlagEndsTheLoopAfterTheCurrentTick) {
  FakeClock clock;
  TimingStats stats;
  std::atomic<bool> stop{false};
  std::uint64_t calls = 0;
  auto tick = [&](const TickInfo& info) noexcept {
    ++calls;
    if (info.tick == 6) stop.store(true);
    return true;
  };
  EXPECT_EQ(run_loop(clock, paced_ms(), tick, stats, stop), 7u);
  EXPECT_EQ(calls, 7u);
}

TEST(RunLoop, TickPathAllocatesNothing) {
  FakeClock clock;
  TimingStats stats;
  std::atomic<bool> stop{false};
  double acc = 0.0;
  auto tick = [&](const TickInfo& info) noexcept {
    acc += static_cast<double>(info.tick);
    clock.now += 20 * kUs;
    return info.tick < 9999;
  };
  test::AllocationGuard guard;
  const std::uint64_t n = run_loop(clock, paced_ms(), tick, stats, stop);
  EXPECT_EQ(guard.allocations(), 0u);
  EXPECT_EQ(n, 10000u);
  EXPECT_EQ(acc, 9999.0 * 10000.0 / 2.0);
}

TEST(LoopConfig, InvalidValuesNameTheField) {
  auto message = [](LoopConfig c) {
    try {
      c.validate();
    } catch (const std::invalid_argument& e) {
      return std::string(e.what());
    }
    return std::string();
  };
  LoopConfig c;
  c.period_s = 0.0;
  EXPECT_NE(message(c).find("rt.period_s"), std::string::npos);
  c = {};
  c.priority = 0;
  EXPECT_NE(message(c).find("rt.priority"), std::string::npos);
  c = {};
  c.cpu = -2;
  EXPECT_NE(message(c).find("rt.cpu"), std::string::npos);
  EXPECT_EQ(message(LoopConfig{}), "");
}

// The real thread in fast mode: the tick runs until it says stop; no timing asserted.
TEST(RtThread, FastModeRunsUntilTheTickStops) {
  LoopConfig c;
  c.paced = false;
  c.lock_memory = false;
  RtThread rt(c);
  std::uint64_t calls = 0;
  auto tick = [&](const TickInfo& info) noexcept {
    ++calls;
    return info.tick < 999;
  };
  rt.start(tick);
  rt.join();
  EXPECT_EQ(calls, 1000u);
  EXPECT_EQ(rt.ticks(), 1000u);
  EXPECT_FALSE(rt.running());
  EXPECT_EQ(rt.stats().report().total.ticks, 1000u);
  // After join() the same loop can be started again; the totals accumulate.
  rt.start(tick);
  EXPECT_THROW(rt.start(tick), std::logic_error);
  rt.join();
  EXPECT_EQ(calls, 2000u);
  EXPECT_EQ(rt.stats().report().total.ticks, 2000u);
}

// A CPU that does not exist cannot be pinned to: the loop says so once and runs anyway.
TEST(RtThread, ImpossibleSetupIsReportedAsAWarningAndTheLoopStillRuns) {
  LoopConfig c;
  c.paced = false;
  c.lock_memory = false;
  c.cpu = CPU_SETSIZE - 1;
  RtThread rt(c);
  auto tick = [](const TickInfo& info) noexcept { return info.tick < 9; };
  const auto warnings = rt.start(tick);
  rt.join();
  ASSERT_EQ(warnings.size(), 1u);
  EXPECT_NE(warnings[0].find("CPU " + std::to_string(CPU_SETSIZE - 1)), std::string::npos)
      << warnings[0];
  EXPECT_EQ(rt.ticks(), 10u);
  // Said once: a restart does not repeat it.
  EXPECT_TRUE(rt.start(tick).empty());
  rt.join();
  EXPECT_EQ(rt.ticks(), 10u);
}

cpu_set_t affinity() {
  cpu_set_t set;
  CPU_ZERO(&set);
  EXPECT_EQ(sched_getaffinity(0, sizeof(set), &set), 0);
  return set;
}

// The daemon's other threads stay off the loop's CPU; threads they create inherit that, and the
// loop's own thread still pins itself to it. Runs in threads of its own (affinity is per thread).
TEST(KeepOffCpu, MovesTheCallerAndItsThreadsOffTheLoopsCpu) {
  if (const cpu_set_t all = affinity(); CPU_COUNT(&all) < 2) {
    GTEST_SKIP() << "one CPU allowed: nothing to move to";
  }
  std::thread([] {
    const cpu_set_t before = affinity();
    EXPECT_FALSE(keep_off_cpu(-1).has_value());
    const cpu_set_t unchanged = affinity();
    EXPECT_TRUE(CPU_EQUAL(&before, &unchanged));
    int cpu = 0;
    while (!CPU_ISSET(static_cast<std::size_t>(cpu), &before)) ++cpu;
    EXPECT_FALSE(keep_off_cpu(cpu).has_value());
    const cpu_set_t after = affinity();
    EXPECT_FALSE(CPU_ISSET(static_cast<std::size_t>(cpu), &after));
    EXPECT_EQ(CPU_COUNT(&after), CPU_COUNT(&before) - 1);
    std::thread([&] {
      const cpu_set_t inherited = affinity();
      EXPECT_TRUE(CPU_EQUAL(&inherited, &after));
    }).join();

    LoopConfig c;
    c.paced = false;
    c.lock_memory = false;
    c.cpu = cpu;
    RtThread rt(c);
    int ran_on = -1;
    auto tick = [&](const TickInfo&) noexcept {
      ran_on = sched_getcpu();
      return false;
    };
    EXPECT_TRUE(rt.start(tick).empty());
    rt.join();
    EXPECT_EQ(ran_on, cpu);
  }).join();
}

// With the loop's CPU the only one allowed, nothing moves and the daemon is told why.
TEST(KeepOffCpu, SaysSoWhenTheLoopsCpuIsTheOnlyOne) {
  std::thread([] {
    const cpu_set_t before = affinity();
    int cpu = 0;
    while (!CPU_ISSET(static_cast<std::size_t>(cpu), &before)) ++cpu;
    cpu_set_t one;
    CPU_ZERO(&one);
    CPU_SET(static_cast<std::size_t>(cpu), &one);
    ASSERT_EQ(sched_setaffinity(0, sizeof(one), &one), 0);
    const auto warning = keep_off_cpu(cpu);
    ASSERT_TRUE(warning.has_value());
    EXPECT_NE(warning->find("only CPU"), std::string::npos) << *warning;
    const cpu_set_t after = affinity();
    EXPECT_TRUE(CPU_EQUAL(&one, &after));
  }).join();
}

// The check of ThreadStackSize.AppliesToThreadsCreatedAfterwards that needs a fresh process: sets
// the stack size, creates one thread and exits 0 if it got kDaemonThreadStackBytes, 1 if not, 2
// on an error.
[[noreturn]] void stack_size_child() {
  if (set_thread_stack_size(kDaemonThreadStackBytes).has_value()) _exit(2);
  std::size_t size = 0;
  pthread_t t;
  auto body = [](void* out) -> void* {
    pthread_attr_t a;
    if (pthread_getattr_np(pthread_self(), &a) == 0) {
      pthread_attr_getstacksize(&a, static_cast<std::size_t*>(out));
      pthread_attr_destroy(&a);
    }
    return nullptr;
  };
  if (pthread_create(&t, nullptr, body, &size) != 0 || pthread_join(t, nullptr) != 0) _exit(2);
  _exit(size == kDaemonThreadStackBytes ? 0 : 1);
}

// Threads created after the call get the stack size asked for (the default is restored after).
// The default attribute is checked in this process; the stack of a thread created afterwards in
// this test binary re-executed (a fresh process): here, after other tests' threads, glibc may
// hand the new thread a cached stack of up to 4 times the size asked for (an earlier thread's
// 8 MiB, RLIMIT_STACK), and a forked child inherits that cache.
TEST(ThreadStackSize, AppliesToThreadsCreatedAfterwards) {
  constexpr const char* kChild = "JOINTRIG_STACK_SIZE_CHILD";
  if (std::getenv(kChild) != nullptr) stack_size_child();

  pthread_attr_t saved;
  ASSERT_EQ(pthread_getattr_default_np(&saved), 0);
  EXPECT_FALSE(set_thread_stack_size(kDaemonThreadStackBytes).has_value());
  pthread_attr_t now;
  ASSERT_EQ(pthread_getattr_default_np(&now), 0);
  std::size_t default_size = 0;
  pthread_attr_getstacksize(&now, &default_size);
  pthread_attr_destroy(&now);
  EXPECT_EQ(default_size, kDaemonThreadStackBytes);
  const auto warning = set_thread_stack_size(1);  // below PTHREAD_STACK_MIN
  ASSERT_TRUE(warning.has_value());
  EXPECT_NE(warning->find("stack size"), std::string::npos) << *warning;
  ASSERT_EQ(pthread_setattr_default_np(&saved), 0);
  pthread_attr_destroy(&saved);

  const pid_t child = fork();
  ASSERT_GE(child, 0);
  if (child == 0) {
    setenv(kChild, "1", 1);
    execl("/proc/self/exe", "rt_core_tests",
          "--gtest_filter=ThreadStackSize.AppliesToThreadsCreatedAfterwards", nullptr);
    _exit(3);
  }
  int status = 0;
  ASSERT_EQ(waitpid(child, &status, 0), child);
  ASSERT_TRUE(WIFEXITED(status));
  EXPECT_EQ(WEXITSTATUS(status), 0) << "1: the thread's stack size differs, 2: an error, 3: exec";
}

TEST(RtThread, PacedLoopStopsOnRequest) {
  LoopConfig c;
  c.period_s = 1e-3;
  c.lock_memory = false;  // do not lock the whole test process
  RtThread rt(c);
  std::atomic<std::uint64_t> calls{0};
  auto tick = [&](const TickInfo&) noexcept {
    calls.fetch_add(1);
    return true;
  };
  rt.start(tick);
  while (calls.load() < 5) std::this_thread::yield();
  rt.request_stop();
  rt.join();
  EXPECT_GE(rt.ticks(), 5u);
  EXPECT_EQ(rt.ticks(), calls.load());
}

}  // namespace
}  // namespace jointrig
