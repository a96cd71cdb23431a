// jointrig_can_io: the CAN rig's per-tick I/O time (read() + write()) at its period over the
// socket pair, against the in-process device emulators, paced on CLOCK_MONOTONIC like the loop.
//   jointrig_can_io [--profile can_cia402] [--ticks 5000]
// Prints p50, p99 and max of the tick's CAN I/O, and the periods with missing feedback.
#include <time.h>

#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>
#include <vector>

#include "rigs/can/can_emulator.hpp"
#include "rigs/can/can_rig.hpp"
#include "rigs/profile/profile.hpp"

int main(int argc, char** argv) {
  std::string profile_name = "can_cia402";
  long ticks = 5000;
  for (int i = 1; i + 1 < argc; i += 2) {
    if (std::strcmp(argv[i], "--profile") == 0) profile_name = argv[i + 1];
    if (std::strcmp(argv[i], "--ticks") == 0) ticks = std::strtol(argv[i + 1], nullptr, 10);
  }
  using namespace jointrig;
  const RigProfile profile = load_profile(profile_name);
  auto rig = make_emulated_can_rig(profile);
  rig->configure();
  rig->activate();
  const auto period_ns = static_cast<std::int64_t>(profile.period_s * 1e9);
  std::vector<double> io_us;
  io_us.reserve(static_cast<std::size_t>(ticks));
  timespec next{};
  clock_gettime(CLOCK_MONOTONIC, &next);
  Sensors s;
  long stale = 0;
  long fault = 0;
  for (long k = 0; k < ticks; ++k) {
    next.tv_nsec += period_ns;
    while (next.tv_nsec >= 1'000'000'000) {
      next.tv_nsec -= 1'000'000'000;
      ++next.tv_sec;
    }
    clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &next, nullptr);
    const std::int64_t t0 = monotonic_ns();
    const RigStatus st = rig->read(s);
    if (st == RigStatus::stale) ++stale;
    if (st == RigStatus::fault) ++fault;
    (void)rig->write(Actuation{0.1, 0.0});
    io_us.push_back((monotonic_ns() - t0) / 1e3);
  }
  rig->deactivate();
  std::sort(io_us.begin(), io_us.end());
  auto q = [&](double p) { return io_us[static_cast<std::size_t>(p * (io_us.size() - 1))]; };
  std::printf(
      "profile %s, %ld ticks at %.0f Hz: CAN I/O per tick p50 %.1f us, p99 %.1f us, "
      "max %.1f us; %ld periods with missing feedback, %ld with a fault\n",
      profile_name.c_str(), ticks, 1.0 / profile.period_s, q(0.5), q(0.99), io_us.back(), stale,
      fault);
  return 0;
}
