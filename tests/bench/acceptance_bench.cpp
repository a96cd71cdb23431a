// The acceptance battery's measurements (daemon/acceptance/tests/, every registered test in
// order, each test's analysis included) on the simulated rig in fast mode: the OfflineExecutor
// with the default profile. Counters: sim_s, the simulated time of all runs; rt_factor, sim_s
// over the wall time of one iteration (issue 14's target: >= 200).

#include <benchmark/benchmark.h>

#include <chrono>

#include "daemon/acceptance/acceptance_test.hpp"
#include "rigs/profile/profile.hpp"

namespace {

using namespace jointrig;
using namespace jointrig::acceptance;

// Counts the ticks of the runs it passes on.
class CountingExecutor final : public RunExecutor {
 public:
  explicit CountingExecutor(RunExecutor& inner) : inner_(inner) {}
  [[nodiscard]] const Rig& rig() const override { return inner_.rig(); }
  void execute(PreparedRun& run) override {
    inner_.execute(run);
    ticks += run.outcome.ticks;
  }
  std::uint64_t ticks = 0;

 private:
  RunExecutor& inner_;
};

void BM_AcceptanceBattery(benchmark::State& state) {
  const RigProfile p = load_profile("default");
  OfflineExecutor offline(p);
  double sim_s = 0.0;
  double wall_s = 0.0;
  for (auto _ : state) {
    CountingExecutor executor(offline);
    boost::json::object identified;
    const boost::json::object settings;
    const auto t0 = std::chrono::steady_clock::now();
    for (const AcceptanceTest* t : all_tests()) {
      TestContext ctx{p, executor, {}, settings, identified, "ttc_mnc"};
      TestOutput o = t->run(ctx);
      for (auto& [k, v] : o.identified) identified[k] = v;
      benchmark::DoNotOptimize(o);
    }
    wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    sim_s = static_cast<double>(executor.ticks) * p.period_s;
  }
  state.counters["sim_s"] = sim_s;
  state.counters["wall_s"] = wall_s;
  state.counters["rt_factor"] = sim_s / wall_s;
}
BENCHMARK(BM_AcceptanceBattery)->Unit(benchmark::kMillisecond)->Iterations(3);

}  // namespace
