#include <benchmark/benchmark.h>

#include "rigs/profile/profile.hpp"
#include "rt_core/controllers/controller.hpp"

namespace {

void BM_ControllerStep(benchmark::State& state, const char* type) {
  const auto profile = jointrig::load_profile("default");
  auto c = jointrig::make_controller({type, {}, {}}, profile.plant, profile.period_s);
  jointrig::Sensors s;
  double t = 0.0;
  for (auto _ : state) {
    s.omega_m_rad_s = 0.01 * std::sin(t);
    s.tau_s_Nm = 0.1 * std::cos(t);
    t += 1e-3;
    benchmark::DoNotOptimize(c.step(s, 1.0));
  }
}
BENCHMARK_CAPTURE(BM_ControllerStep, dob, "dob");
BENCHMARK_CAPTURE(BM_ControllerStep, ltc_dob, "ltc_dob");
BENCHMARK_CAPTURE(BM_ControllerStep, rrc_ltc, "rrc_ltc");
BENCHMARK_CAPTURE(BM_ControllerStep, ttc_mnc, "ttc_mnc");
BENCHMARK_CAPTURE(BM_ControllerStep, ttc_pid, "ttc_pid");
BENCHMARK_CAPTURE(BM_ControllerStep, velocity_pi, "velocity_pi");
BENCHMARK_CAPTURE(BM_ControllerStep, errc_ltc, "errc_ltc");
BENCHMARK_CAPTURE(BM_ControllerStep, force_impulse, "force_impulse");
BENCHMARK_CAPTURE(BM_ControllerStep, force_impulse_ltc, "force_impulse_ltc");

// The same ticks through the limited step (Controller::step with a CommandLimit): `limit_A` the
// current limit, large enough never to be reached, or small enough to saturate every tick (the
// saturation feedback then corrects the states).
void BM_ControllerStepLimited(benchmark::State& state, const char* type, double limit_A) {
  const auto profile = jointrig::load_profile("default");
  auto c = jointrig::make_controller({type, {}, {}}, profile.plant, profile.period_s);
  jointrig::Sensors s;
  double t = 0.0;
  const jointrig::CommandLimit limit{0.0, limit_A};
  for (auto _ : state) {
    s.omega_m_rad_s = 0.01 * std::sin(t);
    s.tau_s_Nm = 0.1 * std::cos(t);
    t += 1e-3;
    benchmark::DoNotOptimize(c.step(s, 1.0, limit));
  }
}
BENCHMARK_CAPTURE(BM_ControllerStepLimited, ttc_mnc_unreached, "ttc_mnc", 1e9);
BENCHMARK_CAPTURE(BM_ControllerStepLimited, ttc_mnc_saturated, "ttc_mnc", 1e-6);
BENCHMARK_CAPTURE(BM_ControllerStepLimited, errc_ltc_unreached, "errc_ltc", 1e9);
BENCHMARK_CAPTURE(BM_ControllerStepLimited, errc_ltc_saturated, "errc_ltc", 1e-6);

}  // namespace
