#include "rt_core/loop/rt_thread.hpp"

#include <pthread.h>
#include <sched.h>
#include <sys/mman.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstring>
#include <ctime>
#include <future>
#include <stdexcept>

namespace jointrig {

namespace {

constexpr std::size_t kStackPrefaultBytes = std::size_t{256} * 1024;

// Touches kStackPrefaultBytes of stack once, so that the tick's stack never page-faults.
[[gnu::noinline]] void prefault_stack() {
  unsigned char stack[kStackPrefaultBytes];
  for (std::size_t i = 0; i < kStackPrefaultBytes; i += 4096) stack[i] = 0;
  asm volatile("" : : "r"(stack) : "memory");  // keeps the stores
}

std::string os_error(int error) {
  return std::string(std::strerror(error));
}

}  // namespace

void LoopConfig::validate() const {
  if (!std::isfinite(period_s) || period_s <= 0.0 || period_s > 1.0) {
    throw std::invalid_argument("rt.period_s must be in (0, 1] s (got " + std::to_string(period_s) +
                                ")");
  }
  if (priority < 1 || priority > 99) {
    throw std::invalid_argument("rt.priority must be a SCHED_FIFO priority 1..99 (got " +
                                std::to_string(priority) + ")");
  }
  if (cpu < -1 || cpu >= CPU_SETSIZE) {
    throw std::invalid_argument("rt.cpu must be -1 (no pinning) or a CPU number (got " +
                                std::to_string(cpu) + ")");
  }
}

std::int64_t MonotonicClock::now_ns() noexcept {
  timespec ts{};
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return static_cast<std::int64_t>(ts.tv_sec) * 1'000'000'000 + ts.tv_nsec;
}

void MonotonicClock::sleep_until(std::int64_t deadline_ns) noexcept {
  timespec ts{};
  ts.tv_sec = static_cast<time_t>(deadline_ns / 1'000'000'000);
  ts.tv_nsec = static_cast<long>(deadline_ns % 1'000'000'000);
  while (clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &ts, nullptr) == EINTR) {
  }
}

std::vector<std::string> apply_realtime_setup(const LoopConfig& config) {
  std::vector<std::string> warnings;
  if (config.lock_memory && mlockall(MCL_CURRENT | MCL_FUTURE) != 0) {
    warnings.push_back("rt: mlockall(MCL_CURRENT | MCL_FUTURE) failed (" + os_error(errno) +
                       "): page faults may add latency; needs CAP_IPC_LOCK or a larger "
                       "RLIMIT_MEMLOCK (ulimit -l)");
  }
  if (config.cpu >= 0) {
    cpu_set_t set;
    CPU_ZERO(&set);
    CPU_SET(static_cast<std::size_t>(config.cpu), &set);
    if (const int e = pthread_setaffinity_np(pthread_self(), sizeof(set), &set); e != 0) {
      warnings.push_back("rt: cannot pin the loop to CPU " + std::to_string(config.cpu) + " (" +
                         os_error(e) + "): running unpinned");
    }
  }
  sched_param param{};
  if (config.paced) {
    param.sched_priority = config.priority;
    if (const int e = pthread_setschedparam(pthread_self(), SCHED_FIFO, &param); e != 0) {
      warnings.push_back("rt: cannot set SCHED_FIFO priority " + std::to_string(config.priority) +
                         " (" + os_error(e) +
                         "): running at normal priority; needs CAP_SYS_NICE or an rtprio limit");
    }
  } else {
    // Fast mode never sleeps: it must not inherit a real-time policy from its creator.
    param.sched_priority = 0;
    pthread_setschedparam(pthread_self(), SCHED_OTHER, &param);
  }
  prefault_stack();
  return warnings;
}

ScopedRealtimePriority::ScopedRealtimePriority(int priority) noexcept {
  sched_param old{};
  if (pthread_getschedparam(pthread_self(), &old_policy_, &old) != 0) return;
  old_priority_ = old.sched_priority;
  if (old_policy_ == SCHED_FIFO && old_priority_ >= priority) return;  // high enough already
  const sched_param p{std::clamp(priority, 1, 99)};
  engaged_ = pthread_setschedparam(pthread_self(), SCHED_FIFO, &p) == 0;
}

ScopedRealtimePriority::~ScopedRealtimePriority() {
  if (!engaged_) return;
  const sched_param p{old_priority_};
  (void)pthread_setschedparam(pthread_self(), old_policy_, &p);
}

std::optional<std::string> keep_off_cpu(int rt_cpu) {
  if (rt_cpu < 0) return std::nullopt;
  cpu_set_t set;
  CPU_ZERO(&set);
  if (sched_getaffinity(0, sizeof(set), &set) != 0) {
    return "rt: cannot read the CPU affinity (" + os_error(errno) +
           "): other threads may run on CPU " + std::to_string(rt_cpu);
  }
  if (rt_cpu >= CPU_SETSIZE) return std::nullopt;  // LoopConfig::validate() reports it
  CPU_CLR(static_cast<std::size_t>(rt_cpu), &set);
  if (CPU_COUNT(&set) == 0) {
    return "rt: CPU " + std::to_string(rt_cpu) +
           " is the only CPU allowed: the other threads share it with the loop";
  }
  if (sched_setaffinity(0, sizeof(set), &set) != 0) {
    return "rt: cannot keep the other threads off CPU " + std::to_string(rt_cpu) + " (" +
           os_error(errno) + ")";
  }
  return std::nullopt;
}

std::optional<std::string> set_thread_stack_size(std::size_t bytes) {
  pthread_attr_t attr;
  if (const int e = pthread_attr_init(&attr); e != 0)
    return "rt: pthread_attr_init: " + os_error(e);
  int e = pthread_attr_setstacksize(&attr, bytes);
  if (e == 0) e = pthread_setattr_default_np(&attr);
  pthread_attr_destroy(&attr);
  if (e != 0) {
    return "rt: cannot set the threads' stack size to " + std::to_string(bytes) + " bytes (" +
           os_error(e) + "): locked memory grows by the default stack per thread";
  }
  return std::nullopt;
}

RtThread::RtThread(const LoopConfig& config, const TimingStats::Config& stats)
    : config_(config), stats_(stats) {
  config_.validate();
}

RtThread::~RtThread() {
  request_stop();
  if (thread_.joinable()) thread_.join();
}

std::vector<std::string> RtThread::start(TickFn tick) {
  if (running() || thread_.joinable()) throw std::logic_error("RtThread::start: already started");
  stop_.store(false, std::memory_order_release);
  ticks_.store(0, std::memory_order_release);
  running_.store(true, std::memory_order_release);
  std::promise<std::vector<std::string>> setup_done;
  auto warnings = setup_done.get_future();
  // The thread owns the promise: start() may return (and its frame vanish) as soon as the
  // warnings are set.
  thread_ = std::thread([this, tick, done = std::move(setup_done)]() mutable {
    ::pthread_setname_np(::pthread_self(), kRtThreadName);
    done.set_value(apply_realtime_setup(config_));
    MonotonicClock clock;
    ticks_.store(run_loop(clock, config_, tick, stats_, stop_), std::memory_order_release);
    running_.store(false, std::memory_order_release);
  });
  std::vector<std::string> fresh;
  for (auto& w : warnings.get()) {
    if (std::find(said_.begin(), said_.end(), w) != said_.end()) continue;
    said_.push_back(w);
    fresh.push_back(std::move(w));
  }
  return fresh;
}

void RtThread::join() {
  if (thread_.joinable()) thread_.join();
}

}  // namespace jointrig
