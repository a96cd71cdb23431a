// force_impulse (Fig. 5.3) and force_impulse_ltc (Fig. 5.5) against the dissertation.

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>

#include "rigs/profile/profile.hpp"
#include "rt_core/controllers/controller.hpp"
#include "rt_core/linear/closed_loop.hpp"
#include "tests/support/closed_loop_sim.hpp"

namespace jointrig {
namespace {

constexpr double kTs = 125e-6;

StateSpace plant_with_environment(const PlantParams& p) {
  PlantModelOptions o;
  o.Ke_Nm_rad = p.Ke_Nm_rad;
  return two_inertia_model(p, o);
}

// (5.8): P_e / P^cmd = omega_ae^4 / (s + omega_ae)^4 for the quadruple-root design, with the
// real minor loops (FPIDO, PI velocity control, LVOB), stepped at Ts = 125 us against the linear
// plant with K_e = K_en. P_e is the integral of the plant's external torque (trapezoidal rule).
TEST(ForceImpulseControl, ImpulseStepFollowsFourthOrderBinomial5_8) {
  const PlantParams p = load_profile("default").plant;
  Controller c = make_controller({"force_impulse", {}, {}}, p, kTs);
  const double p_cmd = 0.2;  // Section 5.3.1
  const int n = 1600;
  const auto trace = test::simulate_loop(
      c, plant_with_environment(p), [&](double) { return p_cmd; }, [](double) { return 0.0; }, n);
  const auto tau_ext = trace.channel("tau_ext_Nm");
  std::vector<double> p_e(tau_ext.size(), 0.0);
  for (std::size_t k = 1; k < tau_ext.size(); ++k) {
    p_e[k] = p_e[k - 1] + 0.5 * kTs * (tau_ext[k - 1] + tau_ext[k]);
  }
  const double a = std::sqrt(p.Ke_Nm_rad / p.Jl_kgm2);
  std::vector<double> expected;
  for (const double t : trace.t_s) {
    const double x = a * t;
    expected.push_back(p_cmd * (1.0 - std::exp(-x) * (1.0 + x + x * x / 2.0 + x * x * x / 6.0)));
  }
  const double e = test::nrmse(p_e, expected);
  std::printf("force_impulse step vs (5.8): NRMSE = %.4f %%\n", 100.0 * e);
  EXPECT_LT(e, 0.01);
  // The torque is a pulse: it returns to zero once the impulse is delivered.
  EXPECT_LT(std::abs(tau_ext.back()), 1e-3 * *std::max_element(tau_ext.begin(), tau_ext.end()));
}

TEST(ForceImpulseControl, ImpulseFeedbackIsTheIntegratedTorsionTorque) {
  const PlantParams p = load_profile("default").plant;
  Controller c = make_controller({"force_impulse", {}, {}}, p, kTs);
  const auto* fb = c.diagram().find("sum:loop_feedback");
  ASSERT_NE(fb, nullptr);
  EXPECT_EQ(fb->inputs, std::vector<std::string>{"P_s_Nms"});
  // P_s_Nms integrates tau_s: a constant 2 N m for 100 samples gives 2 * 100 * Ts.
  Sensors s;
  s.tau_s_Nm = 2.0;
  for (int k = 0; k <= 100; ++k) (void)c.step(s, 0.0);
  EXPECT_NEAR(c.signal(c.signal_index("P_s_Nms")), 2.0 * 100 * kTs, 1e-12);
  EXPECT_EQ(c.design().reference, "P^cmd [N m s]");
}

TEST(ForceImpulseControl, LtcTakesTorqueCommandAndRejectsUnknownOptions) {
  const PlantParams p = load_profile("default").plant;
  const Design d = design_controller({"force_impulse_ltc", {}, {}}, p);
  EXPECT_EQ(d.reference, "tau^cmd [N m]");
  EXPECT_THROW((void)design_controller({"force_impulse_ltc", {{"gamma1", 2.0}}, {}}, p),
               std::invalid_argument);
  // Steady state of the torque loop: tau_ext settles at tau^cmd.
  Controller c = make_controller({"force_impulse_ltc", {}, {}}, p, kTs);
  const auto trace = test::simulate_loop(
      c, plant_with_environment(p), [](double) { return 1.0; }, [](double) { return 0.0; }, 2400);
  EXPECT_NEAR(trace.channel("tau_ext_Nm").back(), 1.0, 1e-3);
}

}  // namespace
}  // namespace jointrig
