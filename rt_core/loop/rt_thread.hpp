#pragma once
// The periodic real-time loop: one thread, SCHED_FIFO at a configured priority, pinned to a
// configured CPU, memory locked (mlockall) and stack prefaulted, woken at absolute deadlines by
// clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME).
//
// Scheduling (run_loop, below; clock-agnostic so that tests drive it with a fake clock):
//   d_0 = start + T; tick k sleeps until d_k, wakes at w_k, runs the tick, ends at e_k.
//   wake-up latency = w_k - d_k, compute time = e_k - w_k, both into TimingStats.
//   d_{k+1} = d_k + T, unless e_k > d_{k+1}: then the tick overran, the overrun is counted and
//   the schedule is re-anchored, d_{k+1} = e_k + T. Missed ticks are never caught up by running
//   ticks back to back.
// Fast mode (paced = false, for simulated rigs): no sleeping and no deadlines, only compute time;
// the thread stays at normal priority (a SCHED_FIFO thread that never sleeps starves the CPU).
//
// Whatever the process is not allowed to do (no CAP_SYS_NICE, RLIMIT_MEMLOCK, a CPU outside its
// cpuset) is reported once, as a warning string returned by RtThread::start() for the caller to
// log; the loop then runs without it. rt_core does not log.

#include <atomic>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <optional>
#include <string>
#include <thread>
#include <type_traits>
#include <utility>
#include <vector>

#include "rt_core/loop/timing_stats.hpp"

namespace jointrig {

struct LoopConfig {
  double period_s = 125e-6;  ///< control period T [s]
  bool paced = true;         ///< true: real time at absolute deadlines; false: fast mode
  int priority = 80;         ///< SCHED_FIFO priority 1..99 (paced mode only)
  int cpu = -1;              ///< CPU to pin the thread to; -1 = do not pin
  bool lock_memory = true;   ///< mlockall(MCL_CURRENT | MCL_FUTURE)

  /// Throws std::invalid_argument naming the field ("rt.period_s", "rt.priority", "rt.cpu").
  void validate() const;
};

/// What the loop tells the tick.
struct TickInfo {
  std::uint64_t tick = 0;        ///< 0, 1, 2, ... since the loop started
  std::int64_t deadline_ns = 0;  ///< this tick's absolute deadline (= wake_ns in fast mode)
  std::int64_t wake_ns = 0;      ///< when the loop woke for it (monotonic clock)
};

/// What the tick asks of the loop for the next tick.
enum class TickNext : std::uint8_t {
  stop,  ///< end the loop
  go,    ///< the next tick at once in fast mode, at the next deadline when paced
  wait,  ///< the next tick at the next deadline, in fast mode too (nothing to hurry: idle)
};

/// A non-owning, non-allocating reference to the tick callable: TickNext(const TickInfo&)
/// noexcept, or bool(const TickInfo&) noexcept (true: go, false: stop). The referenced callable
/// must outlive the loop.
class TickFn {
 public:
  template <class F, class = std::enable_if_t<!std::is_same_v<std::decay_t<F>, TickFn>>>
  TickFn(F& f) noexcept  // NOLINT(google-explicit-constructor): a reference type, like a span
      : object_(&f), call_(&invoke<F>) {
    static_assert(std::is_nothrow_invocable_r_v<TickNext, F&, const TickInfo&> ||
                      std::is_nothrow_invocable_r_v<bool, F&, const TickInfo&>,
                  "the tick must be callable as TickNext(const TickInfo&) noexcept or "
                  "bool(const TickInfo&) noexcept");
  }

  TickNext operator()(const TickInfo& info) const noexcept { return call_(object_, info); }

 private:
  template <class F>
  static TickNext invoke(void* object, const TickInfo& info) noexcept {
    if constexpr (std::is_same_v<std::invoke_result_t<F&, const TickInfo&>, TickNext>) {
      return (*static_cast<F*>(object))(info);
    } else {
      return (*static_cast<F*>(object))(info) ? TickNext::go : TickNext::stop;
    }
  }

  void* object_;
  TickNext (*call_)(void*, const TickInfo&) noexcept;
};

/// The real clock: CLOCK_MONOTONIC, absolute sleeps.
struct MonotonicClock {
  std::int64_t now_ns() noexcept;
  void sleep_until(std::int64_t deadline_ns) noexcept;
};

/// Runs ticks until `stop` is set or the tick returns TickNext::stop; returns the number of
/// ticks run. Clock: `std::int64_t now_ns() noexcept`, `void sleep_until(std::int64_t) noexcept`.
/// In fast mode a tick that returns TickNext::wait makes the next one wait for its deadline
/// (one period after the waiting tick's wake-up), so that an idle fast loop does not spin.
/// Allocates nothing.
template <class Clock>
std::uint64_t run_loop(Clock& clock, const LoopConfig& config, TickFn tick, TimingStats& stats,
                       const std::atomic<bool>& stop) noexcept {
  const auto period_ns = static_cast<std::int64_t>(std::llround(config.period_s * 1e9));
  std::int64_t deadline = clock.now_ns() + period_ns;
  std::uint64_t k = 0;
  bool paced = config.paced;
  while (!stop.load(std::memory_order_acquire)) {
    std::int64_t wake = 0;
    if (paced) {
      clock.sleep_until(deadline);
      wake = clock.now_ns();
    } else {
      wake = clock.now_ns();
      deadline = wake;
    }
    const TickNext next = tick(TickInfo{k, deadline, wake});
    const std::int64_t end = clock.now_ns();
    ++k;
    if (paced) {
      stats.record(wake - deadline, end - wake);
      deadline += period_ns;
      if (end > deadline) {
        stats.record_overrun();
        deadline = end + period_ns;
      }
    } else {
      stats.record_compute(end - wake);
      deadline = wake + period_ns;
    }
    if (next == TickNext::stop) break;
    paced = config.paced || next == TickNext::wait;
  }
  return k;
}

/// The loop thread's name (ps -L, top -H, /proc/PID/task/TID/comm).
inline constexpr const char* kRtThreadName = "jointrig-loop";

/// Owns the loop thread and its timing statistics.
class RtThread {
 public:
  /// Validates the configuration (std::invalid_argument naming the field).
  explicit RtThread(const LoopConfig& config, const TimingStats::Config& stats = {});
  ~RtThread();
  RtThread(const RtThread&) = delete;
  RtThread& operator=(const RtThread&) = delete;

  /// Starts the thread and blocks until its real-time setup is done; returns one warning for
  /// each part of the setup the process was not allowed to do, each said once: a restart of
  /// the same RtThread returns only warnings it has not returned before. Throws
  /// std::logic_error if the loop is already running.
  std::vector<std::string> start(TickFn tick);
  /// Asks the loop to end after the current tick. Any thread.
  void request_stop() noexcept { stop_.store(true, std::memory_order_release); }
  /// Waits for the loop to end (after request_stop() or the tick returning false).
  void join();
  /// True between start() and the end of the loop.
  [[nodiscard]] bool running() const noexcept { return running_.load(std::memory_order_acquire); }
  /// Ticks run by the last loop, once it has ended.
  [[nodiscard]] std::uint64_t ticks() const noexcept {
    return ticks_.load(std::memory_order_acquire);
  }

  [[nodiscard]] const LoopConfig& config() const noexcept { return config_; }
  [[nodiscard]] TimingStats& stats() noexcept { return stats_; }
  [[nodiscard]] const TimingStats& stats() const noexcept { return stats_; }

 private:
  LoopConfig config_;
  TimingStats stats_;
  std::thread thread_;
  std::atomic<bool> stop_{false};
  std::atomic<bool> running_{false};
  std::atomic<std::uint64_t> ticks_{0};
  std::vector<std::string> said_;  // warnings already returned
};

/// Applies the real-time setup of `config` to the calling thread; returns what could not be
/// done, one message each. Used by RtThread; exposed for the latency benchmark.
std::vector<std::string> apply_realtime_setup(const LoopConfig& config);

/// Runs the calling thread at SCHED_FIFO `priority` for its lifetime, then restores the thread's
/// policy and priority. For the control thread's work on the bus while the loop is parked
/// (enabling the drives, an operator's reset, the bring-up check): that work runs bus periods
/// itself, the daemon's heartbeat among them, and at normal priority on a loaded machine it fell
/// silent for 56 to 103 ms, past the CAN drives' 50 ms heartbeat consumer time. Where the
/// process may not (no CAP_SYS_NICE), the thread stays as it was: engaged() says so.
class ScopedRealtimePriority {
 public:
  explicit ScopedRealtimePriority(int priority) noexcept;
  ~ScopedRealtimePriority();
  ScopedRealtimePriority(const ScopedRealtimePriority&) = delete;
  ScopedRealtimePriority& operator=(const ScopedRealtimePriority&) = delete;
  [[nodiscard]] bool engaged() const noexcept { return engaged_; }

 private:
  int old_policy_ = 0;
  int old_priority_ = 0;
  bool engaged_ = false;
};

/// Moves the calling thread, and so every thread it creates afterwards, off the loop's CPU
/// `rt_cpu` onto the other CPUs it may use: the HTTP, recorder and scheduler threads, and the
/// kernel work their sockets and files cause, then leave that CPU to the loop (the loop's own
/// thread pins itself back to it). Call it before any other thread is started. Returns a
/// warning when it cannot (rt_cpu is the only CPU allowed, or the call failed); -1 does nothing.
std::optional<std::string> keep_off_cpu(int rt_cpu);

/// The stack size of every thread the process creates from now on (pthread_setattr_default_np).
/// The loop locks the process's memory (mlockall with MCL_FUTURE), which makes each thread's whole
/// stack resident: glibc's default, RLIMIT_STACK (8 MiB), would cost 8 MiB of RAM per thread.
/// Call it before any other thread is started; returns a warning when it cannot.
std::optional<std::string> set_thread_stack_size(std::size_t bytes);
/// What the daemon sets: room for the loop's prefaulted 256 KiB; 1 MiB, the sanitizers' larger
/// frames 2 MiB. With the daemon's 13 threads the stacks are 13 MiB of locked memory (26 MiB at
/// 2 MiB each, which was half of the idle daemon's anonymous memory).
#if defined(__SANITIZE_ADDRESS__) || defined(__SANITIZE_THREAD__)
inline constexpr std::size_t kDaemonThreadStackBytes = std::size_t{2} * 1024 * 1024;
#else
inline constexpr std::size_t kDaemonThreadStackBytes = std::size_t{1} * 1024 * 1024;
#endif

}  // namespace jointrig
