// Frequency response of the 10th-order ERRC open loop (4.25) at 1000 log-spaced frequencies.
// Without a registered errc_ltc the benchmarks fail (SkipWithError) rather than time something
// else.

#include <benchmark/benchmark.h>

#include <algorithm>
#include <optional>

#include "rigs/profile/profile.hpp"
#include "rt_core/analysis/frequency_response.hpp"
#include "rt_core/analysis/joint_loop.hpp"
#include "rt_core/analysis/loop_cut.hpp"

namespace {

using namespace jointrig;

std::optional<StateSpace> errc_open_loop() {
  const auto types = controller_types();
  if (std::find(types.begin(), types.end(), "errc_ltc") == types.end()) return std::nullopt;
  const auto profile = load_profile("default");
  const Diagram loop =
      analysis::joint_loop({"errc_ltc", {}, {}}, profile.plant, profile.period_s, {});
  return analysis::open_loop(loop, analysis::kLoopFeedback);
}

void BM_ErrcOpenLoop1000Points(benchmark::State& state) {
  const auto loop = errc_open_loop();
  if (!loop) {
    state.SkipWithError("errc_ltc is not a registered controller type");
    return;
  }
  const StateSpace& l = *loop;
  const auto w = analysis::logspace(1.0, 1e5, 1000);
  for (auto _ : state) {
    const analysis::FrequencyResponse fr(l);  // includes the Hessenberg reduction
    benchmark::DoNotOptimize(fr.siso(w));
  }
  state.SetLabel("errc_ltc open loop, " + std::to_string(l.states()) + " states");
}
BENCHMARK(BM_ErrcOpenLoop1000Points)->Unit(benchmark::kMicrosecond);

// The same with a dense LU solve per frequency (StateSpace::frequency_response), for comparison.
void BM_ErrcOpenLoop1000PointsDense(benchmark::State& state) {
  const auto loop = errc_open_loop();
  if (!loop) {
    state.SkipWithError("errc_ltc is not a registered controller type");
    return;
  }
  const StateSpace& l = *loop;
  const auto w = analysis::logspace(1.0, 1e5, 1000);
  for (auto _ : state) {
    for (const double x : w) benchmark::DoNotOptimize(l.frequency_response(x));
  }
  state.SetLabel("errc_ltc open loop, " + std::to_string(l.states()) + " states");
}
BENCHMARK(BM_ErrcOpenLoop1000PointsDense)->Unit(benchmark::kMicrosecond);

}  // namespace
