// What the pre-run stability check (daemon/plan/stability_check.hpp) costs the submit that runs it:
// each example plan (rigs/plans/) on the default 8 kHz profile, and errc_ltc on the 1 kHz
// profile with one period of delay. It runs on the HTTP thread that takes the submit (or in
// `jointrig run`), never on the tick.

#include <benchmark/benchmark.h>

#include <fstream>
#include <iterator>
#include <string>

#include "daemon/plan/plan.hpp"
#include "daemon/plan/stability_check.hpp"

namespace {

using namespace jointrig;

std::string read(const std::string& path) {
  std::ifstream in(path);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

void check(benchmark::State& state, const std::string& plan_json, const std::string& profile_name) {
  const RigProfile profile = load_profile(profile_name);
  const auto plan = for_profile(parse_plan(plan_json), profile);
  check_plan(*plan, profile);
  double z = 0.0;
  for (auto _ : state) {
    const StabilityReport r = check_stability(*plan, profile);
    z = r.max_abs_z;
    benchmark::DoNotOptimize(z);
  }
  state.counters["max_abs_z"] = z;
}

void example(benchmark::State& state, const char* name) {
  check(state, read(std::string(JOINTRIG_SOURCE_DIR_PATH) + "/rigs/plans/" + name + ".json"),
        "default");
}

BENCHMARK_CAPTURE(example, step, "step")->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(example, backdrive, "backdrive")->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(example, frf, "frf")->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(example, contact, "contact")->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(example, ke_sweep, "ke_sweep")->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(example, ke_sweep_rrc, "ke_sweep_rrc")->Unit(benchmark::kMillisecond);

void BM_StabilityCheckErrcLtc1kHzDelay1(benchmark::State& state) {
  check(state,
        R"({"type":"step","controller":{"type":"errc_ltc"},"duration_s":0.5,
            "reference":{"type":"step","amplitude":1.0}})",
        "sim_1khz");
}
BENCHMARK(BM_StabilityCheckErrcLtc1kHzDelay1)->Unit(benchmark::kMillisecond);

}  // namespace
