// jointrig_rt_latency: runs the real-time loop (RtThread, paced) for a given time with a tick that
// does the supervisor's work on a synthetic sensor frame, and prints the wake-up latency and
// compute-time percentiles from the loop's own histograms. Used by scripts/bench-latency next
// to cyclictest; not a test (timing is measured, never asserted).

#include <CLI/CLI.hpp>
#include <cmath>
#include <cstdio>
#include <iostream>

#include "rt_core/loop/rt_thread.hpp"
#include "rt_core/loop/supervisor.hpp"

int main(int argc, char** argv) {
  CLI::App app{"jointrig_rt_latency: wake-up latency of the jointrig real-time loop"};
  double period_us = 125.0;
  double duration_s = 60.0;
  int priority = 80;
  int cpu = -1;
  bool json = false;
  bool fields = false;
  app.add_option("--period-us", period_us, "Loop period [us]");
  app.add_option("--duration-s", duration_s, "How long to run [s]");
  app.add_option("--priority", priority, "SCHED_FIFO priority");
  app.add_option("--cpu", cpu, "CPU to pin to (-1: do not pin)");
  app.add_flag("--json", json, "Print JSON");
  app.add_flag("--fields", fields,
               "Print one line for scripts: samples overruns, then latency and compute "
               "p50 p99 p99.9 max [us]");
  CLI11_PARSE(app, argc, argv);

  using namespace jointrig;
  LoopConfig config;
  config.period_s = period_us * 1e-6;
  config.priority = priority;
  config.cpu = cpu;
  config.paced = true;
  RtThread rt(config);

  Limits limits{12.0, 30.0, 10.0, -3.2, 3.2, 20.0};
  SafetySignals signals;
  SupervisorParams params = SupervisorParams::for_limits(limits, config.period_s);
  params.watchdog_timeout_s = 0.0;
  Supervisor supervisor(params, signals);
  const auto ticks = static_cast<std::uint64_t>(std::llround(duration_s / config.period_s));
  Sensors s;
  s.valid = 0xff;
  auto tick = [&](const TickInfo& info) noexcept {
    s.sequence = info.tick + 1;
    s.tau_s_Nm = 5.0 * std::sin(1e-3 * static_cast<double>(info.tick));
    const bool ok = supervisor.check(s, RigStatus::ok, info.wake_ns, info.tick);
    const Actuation out = supervisor.limit({ok ? 1.0 : 0.0, 0.0});
    s.iq_A = out.iq_ref_A;
    return info.tick + 1 < ticks;
  };
  for (const auto& w : rt.start(tick)) std::cerr << "warning: " << w << "\n";
  rt.join();

  const TimingSummary t = rt.stats().report().total;
  const auto us = [](std::int64_t ns) { return static_cast<double>(ns) * 1e-3; };
  if (fields) {
    std::printf("%llu %llu %.1f %.1f %.1f %.1f %.1f %.1f %.1f %.1f\n",
                static_cast<unsigned long long>(t.ticks),
                static_cast<unsigned long long>(t.overruns), us(t.wake_latency.p50_ns),
                us(t.wake_latency.p99_ns), us(t.wake_latency.p999_ns), us(t.wake_latency.max_ns),
                us(t.compute.p50_ns), us(t.compute.p99_ns), us(t.compute.p999_ns),
                us(t.compute.max_ns));
  } else if (json) {
    std::printf(
        "{\"samples\": %llu, \"overruns\": %llu, \"latency_us\": {\"p50\": %.1f, \"p99\": %.1f, "
        "\"p999\": %.1f, \"max\": %.1f}, \"compute_us\": {\"p50\": %.1f, \"p99\": %.1f, "
        "\"p999\": %.1f, \"max\": %.1f}}\n",
        static_cast<unsigned long long>(t.ticks), static_cast<unsigned long long>(t.overruns),
        us(t.wake_latency.p50_ns), us(t.wake_latency.p99_ns), us(t.wake_latency.p999_ns),
        us(t.wake_latency.max_ns), us(t.compute.p50_ns), us(t.compute.p99_ns),
        us(t.compute.p999_ns), us(t.compute.max_ns));
  } else {
    std::printf("samples %llu, overruns %llu\n", static_cast<unsigned long long>(t.ticks),
                static_cast<unsigned long long>(t.overruns));
    std::printf("wake-up latency [us]: p50 %.1f  p99 %.1f  p99.9 %.1f  max %.1f\n",
                us(t.wake_latency.p50_ns), us(t.wake_latency.p99_ns), us(t.wake_latency.p999_ns),
                us(t.wake_latency.max_ns));
    std::printf("compute time    [us]: p50 %.1f  p99 %.1f  p99.9 %.1f  max %.1f\n",
                us(t.compute.p50_ns), us(t.compute.p99_ns), us(t.compute.p999_ns),
                us(t.compute.max_ns));
  }
  return 0;
}
