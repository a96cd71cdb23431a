// jointrig_can_latency: the CAN rig's loop as the daemon runs it (RtLoop on a paced RtThread,
// SCHED_FIFO and pinned where allowed, the supervisor with the profile's limits, a zero command),
// on the emulated CAN rig (in-process device emulators over the socket pair) at the profile's
// period, for a given time. Prints the loop's wake-up latency and its tick time (rig.read(), which
// waits for the period's feedback frames up to can.feedback_deadline_s, the supervisor and
// rig.write(): the per-tick CAN I/O), and the periods with missing feedback. Used by
// scripts/bench-can-latency next to cyclictest; not a test (timing is measured, never asserted).
//   jointrig_can_latency [--profile can_cia402] [--duration-s 30] [--priority 80] [--cpu -1]
//                        [--fields]
#include <CLI/CLI.hpp>
#include <cmath>
#include <cstdio>
#include <exception>
#include <iostream>

#include "rigs/can/can_rig.hpp"
#include "rigs/profile/profile.hpp"
#include "rt_core/loop/rt_loop.hpp"
#include "rt_core/loop/rt_thread.hpp"
#include "rt_core/loop/supervisor.hpp"

namespace {

int run(int argc, char** argv) {
  CLI::App app{"jointrig_can_latency: the CAN rig's loop, wake-up latency and tick time"};
  std::string profile_name = "can_cia402";
  double duration_s = 30.0;
  int priority = 80;
  int cpu = -1;
  bool fields = false;
  app.add_option("--profile", profile_name, "A profile with a [can] section");
  app.add_option("--duration-s", duration_s, "How long to run [s]");
  app.add_option("--priority", priority, "SCHED_FIFO priority");
  app.add_option("--cpu", cpu, "CPU to pin the loop to (-1: do not pin)");
  app.add_flag("--fields", fields,
               "One line for scripts: ticks overruns, latency p50 p99 p99.9 max, tick p50 p99 "
               "p99.9 max [us], periods with missing feedback, late frames");
  CLI11_PARSE(app, argc, argv);

  using namespace jointrig;
  const RigProfile profile = load_profile(profile_name);
  auto made = make_emulated_can_rig(profile);
  auto& rig = static_cast<CanRig&>(*made);
  rig.configure();
  rig.activate();
  SafetySignals signals;
  SupervisorParams params = SupervisorParams::for_limits(profile.limits, rig.period_s());
  params.watchdog_timeout_s = 0.0;
  Supervisor supervisor(params, signals);
  RtLoop loop(rig, supervisor, nullptr, false);

  LoopConfig config;
  config.period_s = rig.period_s();
  config.priority = priority;
  config.cpu = cpu;
  config.paced = true;
  RtThread rt(config);
  const auto ticks = static_cast<std::uint64_t>(std::llround(duration_s / config.period_s));
  auto tick = [&](const TickInfo& info) noexcept {
    (void)loop.tick(info.wake_ns);
    return info.tick + 1 < ticks;
  };
  const std::uint64_t missing0 = rig.health().missing_frames.load();
  const std::uint64_t complete0 = rig.health().complete_periods.load();
  const std::uint64_t periods0 = rig.health().periods.load();
  const std::uint64_t late0 = rig.health().late_frames.load();
  for (const auto& w : rt.start(tick)) std::cerr << "warning: " << w << "\n";
  rt.join();
  const std::uint64_t incomplete =
      (rig.health().periods.load() - periods0) - (rig.health().complete_periods.load() - complete0);
  const std::uint64_t missing = rig.health().missing_frames.load() - missing0;
  const std::uint64_t late = rig.health().late_frames.load() - late0;
  const TripRecord trip = signals.trip();
  rig.deactivate();

  const TimingSummary t = rt.stats().report().total;
  const auto us = [](std::int64_t ns) { return static_cast<double>(ns) * 1e-3; };
  if (trip.reason != TripReason::none) {
    std::cerr << "note: the supervisor tripped (" << to_string(trip.reason) << ") at tick "
              << trip.tick << "; the loop ticked on at zero\n";
  }
  if (fields) {
    std::printf("%llu %llu %.1f %.1f %.1f %.1f %.1f %.1f %.1f %.1f %llu %llu\n",
                static_cast<unsigned long long>(t.ticks),
                static_cast<unsigned long long>(t.overruns), us(t.wake_latency.p50_ns),
                us(t.wake_latency.p99_ns), us(t.wake_latency.p999_ns), us(t.wake_latency.max_ns),
                us(t.compute.p50_ns), us(t.compute.p99_ns), us(t.compute.p999_ns),
                us(t.compute.max_ns), static_cast<unsigned long long>(incomplete),
                static_cast<unsigned long long>(late));
  } else {
    std::printf("profile %s, %llu ticks at %.0f Hz, overruns %llu\n", profile_name.c_str(),
                static_cast<unsigned long long>(t.ticks), 1.0 / config.period_s,
                static_cast<unsigned long long>(t.overruns));
    std::printf("wake-up latency [us]: p50 %.1f  p99 %.1f  p99.9 %.1f  max %.1f\n",
                us(t.wake_latency.p50_ns), us(t.wake_latency.p99_ns), us(t.wake_latency.p999_ns),
                us(t.wake_latency.max_ns));
    std::printf("tick (CAN I/O) [us]: p50 %.1f  p99 %.1f  p99.9 %.1f  max %.1f\n",
                us(t.compute.p50_ns), us(t.compute.p99_ns), us(t.compute.p999_ns),
                us(t.compute.max_ns));
    std::printf("periods with missing feedback %llu (%llu frames), late frames %llu\n",
                static_cast<unsigned long long>(incomplete),
                static_cast<unsigned long long>(missing), static_cast<unsigned long long>(late));
  }
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  try {
    return run(argc, argv);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "jointrig_can_latency: %s\n", e.what());
    return 1;
  }
}
