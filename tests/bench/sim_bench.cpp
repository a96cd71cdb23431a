// The one tick (rt_core/loop/rt_loop.hpp) in the offline loop on the simulated rig: 10 s at 8 kHz
// (80 000 ticks) of read -> supervisor -> controller -> supervisor -> write -> record, the
// profile's integrator (exponential) and substeps, realistic sensors and noise, a bilateral
// environment. Real-time factor = 10 s / (time per iteration); the goal is >= 500 (under 20 ms).

#include <benchmark/benchmark.h>

#include "rigs/profile/profile.hpp"
#include "rigs/sim/sim_rig.hpp"
#include "rt_core/loop/rt_loop.hpp"

namespace {

using namespace jointrig;

void BM_SimClosedLoop10s(benchmark::State& state, const char* controller) {
  const RigProfile p = load_profile("default");
  SimConfig sim = p.sim;
  if (state.range(0) > 0) sim.substeps = static_cast<int>(state.range(0));
  sim.environment.mode = EnvironmentMode::bilateral;
  const auto ticks = static_cast<std::uint64_t>(10.0 / p.period_s);
  const ExperimentSignals signals{Signal::square(4.0, 0.5, 1.0, 0.5, 0.1), Signal::constant(0.0),
                                  Signal::constant(0.0)};
  SimRig rig(sim, p.period_s);
  Recording rec(recording_channels(rig.channels()), ticks, p.period_s);
  for (auto _ : state) {
    state.PauseTiming();
    rig.activate();
    PreparedRun run(
        std::make_unique<Controller>(make_controller({controller, {}, {}}, p.plant, p.period_s)),
        signals, ticks);
    run.recording = &rec;
    rec.clear();
    SupervisorParams sp = SupervisorParams::for_limits(p.limits, p.period_s);
    sp.watchdog_timeout_s = 0.0;
    SafetySignals safety;
    Supervisor supervisor(sp, safety);
    RtLoop loop(rig, supervisor, nullptr, true);
    state.ResumeTiming();
    const LoopOutcome out = run_offline(loop, run);
    benchmark::DoNotOptimize(out.ticks);
    if (out.end != LoopOutcome::End::completed) state.SkipWithError("run stopped");
  }
  state.counters["real_time_factor"] = benchmark::Counter(
      10.0 * static_cast<double>(state.iterations()), benchmark::Counter::kIsRate);
  state.counters["substeps"] = sim.substeps;
}
// Argument: substeps (0: the profile's, 4).
BENCHMARK_CAPTURE(BM_SimClosedLoop10s, errc_ltc, "errc_ltc")
    ->Arg(0)
    ->Arg(2)
    ->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_SimClosedLoop10s, force_impulse_ltc, "force_impulse_ltc")
    ->Arg(0)
    ->Unit(benchmark::kMillisecond);

void BM_SimRigWrite(benchmark::State& state) {
  const RigProfile p = load_profile("default");
  SimRig rig(p.sim, p.period_s);
  rig.activate();
  Sensors s;
  double k = 0.0;
  for (auto _ : state) {
    (void)rig.read(s);
    (void)rig.write({0.1 * std::sin(k += 1e-3), 0.0});
    benchmark::DoNotOptimize(s);
  }
}
BENCHMARK(BM_SimRigWrite);

// The sensor noise's generator alone.
void BM_RngGaussian(benchmark::State& state) {
  Rng rng(1);
  for (auto _ : state) benchmark::DoNotOptimize(rng.gaussian());
}
BENCHMARK(BM_RngGaussian);

}  // namespace
