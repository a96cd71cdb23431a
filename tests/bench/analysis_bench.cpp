// Frequency response of the 10th-order ERRC open loop (4.25) at 1000 log-spaced frequencies.
// Uses the real errc_ltc loop where that controller is registered, else a 10th-order stand-in
// (the label says which).

#include <benchmark/benchmark.h>

#include <algorithm>
#include <random>

#include "rigs/profile.hpp"
#include "rt_core/analysis/frequency_response.hpp"
#include "rt_core/analysis/joint_loop.hpp"
#include "rt_core/analysis/loop_cut.hpp"

namespace {

using namespace jointrig;

StateSpace errc_open_loop(std::string& label) {
  const auto types = controller_types();
  if (std::find(types.begin(), types.end(), "errc_ltc") != types.end()) {
    const auto profile = load_profile("default");
    const Diagram loop =
        analysis::joint_loop({"errc_ltc", {}, {}}, profile.plant, profile.period_s, {});
    label = "errc_ltc open loop";
    return analysis::open_loop(loop, analysis::kLoopFeedback);
  }
  // Stand-in: a stable random 10th-order SISO system with poles spread over 1e1..1e4 rad/s.
  std::mt19937 gen(42);
  std::normal_distribution<double> dist;
  Eigen::MatrixXd a(10, 10), b(10, 1), c(1, 10);
  for (int i = 0; i < 10; ++i) {
    for (int j = 0; j < 10; ++j) a(i, j) = 100.0 * dist(gen);
    a(i, i) -= 1000.0;
    b(i, 0) = dist(gen);
    c(0, i) = dist(gen);
  }
  label = "10th-order stand-in";
  return {a, b, c, Eigen::MatrixXd::Zero(1, 1)};
}

void BM_ErrcOpenLoop1000Points(benchmark::State& state) {
  std::string label;
  const StateSpace l = errc_open_loop(label);
  const auto w = analysis::logspace(1.0, 1e5, 1000);
  for (auto _ : state) {
    const analysis::FrequencyResponse fr(l);  // includes the Hessenberg reduction
    benchmark::DoNotOptimize(fr.siso(w));
  }
  state.SetLabel(label + ", " + std::to_string(l.states()) + " states");
}
BENCHMARK(BM_ErrcOpenLoop1000Points)->Unit(benchmark::kMicrosecond);

// The same with a dense LU solve per frequency (StateSpace::frequency_response), for comparison.
void BM_ErrcOpenLoop1000PointsDense(benchmark::State& state) {
  std::string label;
  const StateSpace l = errc_open_loop(label);
  const auto w = analysis::logspace(1.0, 1e5, 1000);
  for (auto _ : state) {
    for (const double x : w) benchmark::DoNotOptimize(l.frequency_response(x));
  }
  state.SetLabel(label + ", " + std::to_string(l.states()) + " states");
}
BENCHMARK(BM_ErrcOpenLoop1000PointsDense)->Unit(benchmark::kMicrosecond);

}  // namespace
