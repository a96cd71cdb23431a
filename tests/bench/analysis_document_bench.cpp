// What one POST /api/v1/analysis/{kind} costs the HTTP thread that serves it: the shared
// analysis (daemon/plan/analysis_document.hpp: design, joint loop, response, JSON document) and the
// serialisation of its answer. The typical request and the heaviest ones the API's limits allow
// (5000 points, 8 K_e ratios; ke-boundary over the widest finite search).

#include <benchmark/benchmark.h>

#include "daemon/plan/analysis_document.hpp"
#include "web/json_text.hpp"

namespace {

using namespace jointrig;

void run(benchmark::State& state, const AnalysisRequest& r) {
  const RigProfile profile = load_profile("default");
  std::size_t bytes = 0;
  for (auto _ : state) {
    const std::string body = json_text(analyze(r, profile).document);
    bytes = body.size();
    benchmark::DoNotOptimize(body.data());
  }
  state.counters["response_bytes"] = static_cast<double>(bytes);
}

AnalysisRequest request(const std::string& what, const std::string& controller, int points) {
  AnalysisRequest r;
  r.what = what;
  r.controller.type = controller;
  r.points = points;
  return r;
}

void BM_ApiBodeErrcLtc1000(benchmark::State& state) {
  run(state, request("bode", "errc_ltc", 1000));
}
BENCHMARK(BM_ApiBodeErrcLtc1000)->Unit(benchmark::kMicrosecond);

void BM_ApiMarginsRrcLtcTableSweep(benchmark::State& state) {
  AnalysisRequest r = request("margins", "rrc_ltc", 1000);
  r.ke_ratios = {0.5, 1.0, 2.0, 3.0, 4.0, 5.0, 5.5};
  run(state, r);
}
BENCHMARK(BM_ApiMarginsRrcLtcTableSweep)->Unit(benchmark::kMillisecond);

void BM_ApiDrivabilityErrcLtc8x5000(benchmark::State& state) {
  AnalysisRequest r = request("drivability", "errc_ltc", 5000);
  r.ke_ratios = {0.5, 1.0, 1.5, 2.0, 3.0, 4.0, 5.0, 5.5};
  run(state, r);
}
BENCHMARK(BM_ApiDrivabilityErrcLtc8x5000)->Unit(benchmark::kMillisecond);

void BM_ApiRobustnessErrcLtc8x5000(benchmark::State& state) {
  AnalysisRequest r = request("robustness", "errc_ltc", 5000);
  r.ke_ratios = {0.5, 1.0, 1.5, 2.0, 3.0, 4.0, 5.0, 5.5};
  run(state, r);
}
BENCHMARK(BM_ApiRobustnessErrcLtc8x5000)->Unit(benchmark::kMillisecond);

void BM_ApiKeBoundaryErrcLtcWidest(benchmark::State& state) {
  AnalysisRequest r = request("ke-boundary", "errc_ltc", 2);
  r.ke_min = 1e-300;
  r.ke_max = 1e300;
  run(state, r);
}
BENCHMARK(BM_ApiKeBoundaryErrcLtcWidest)->Unit(benchmark::kMillisecond);

}  // namespace
