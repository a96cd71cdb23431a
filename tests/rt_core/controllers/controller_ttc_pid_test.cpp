// The ttc_pid controller (Fig. A.2) against (A.2)-(A.3), built here from the printed formulas.

#include <gtest/gtest.h>

#include <cmath>

#include "rigs/profile/profile.hpp"
#include "rt_core/controllers/controller.hpp"
#include "rt_core/linear/closed_loop.hpp"
#include "rt_core/linear/plant_model.hpp"
#include "tests/support/closed_loop_sim.hpp"
#include "tests/support/controller_probe.hpp"
#include "tests/support/diagram_tools.hpp"
#include "tests/support/transfer_function.hpp"

namespace jointrig {
namespace {

constexpr double kTs = 125e-6;
using cd = std::complex<double>;

PlantParams nominal() {
  return load_profile("default").plant;
}

struct Forms {
  test::TransferFunction closed;  // (A.2)-(A.3)
  test::TransferFunction open;    // C(s) P(s): (A.3) without the numerator
};

Forms forms(const PlantParams& p, const Design& d) {
  const double jm = p.Jm_kgm2, jl = p.Jl_kgm2, ks = p.Ks_Nm_rad, rg = p.Rg, kt = p.Kt_Nm_A;
  const double c = ks * kt / (jm * rg);
  const double wr2 = ks * (1.0 / (jm * rg * rg) + 1.0 / jl);
  const double kp = d.gain("K_p"), ki = d.gain("K_i"), kd = d.gain("K_d");
  const double gp = d.gain("g_pd_rad_s");
  const test::Poly num{c * ki * gp, c * (kp * gp + ki), c * (kd * gp + kp)};  // (A.2)
  const test::Poly den{c * ki * gp, c * kp * gp + c * ki + gp * wr2, c * kp + c * kd * gp + wr2, gp,
                       1.0};  // (A.3)
  return {{num, den}, {num, {0.0, gp * wr2, wr2, gp, 1.0}}};
}

TEST(ControllerTtcPid, LinearLoopIsA2A3) {
  PlantParams p = nominal();
  p.Dm_Nms_rad = 0.0;
  const Controller c = make_controller({"ttc_pid", {}, {}}, p, kTs);
  const Forms f = forms(p, c.design());
  const Diagram cl = close_loop(c.diagram(), two_inertia_model(p, {}), {"plant.tau_s_Nm"});
  const StateSpace m = cl.linear_model();
  const StateSpace open = test::cut_at(cl, "ctrl.loop_feedback").linear_model();
  for (const double w : test::logspace(1.0, 1e4, 50)) {
    const cd h = m.frequency_response(w)(0, 0);
    EXPECT_LT(std::abs(h - f.closed.at_omega(w)), 1e-9 * std::abs(f.closed.at_omega(w))) << w;
    const cd o = open.frequency_response(w)(0, 0);
    EXPECT_LT(std::abs(o - f.open.at_omega(w)), 1e-9 * std::abs(f.open.at_omega(w))) << w;
  }
}

// Time domain: 4 N m command over 60 ms against the exact step response of (A.2). At
// Ts = 125 us the sampled loop differs from the continuous (A.2) by about 1.4 % NRMSE (the pseudo
// differentiator runs at g_pd = 1400 rad/s, g_pd Ts = 0.175), and the difference halves with Ts.
TEST(ControllerTtcPid, StepResponseMatchesA2) {
  const std::pair<double, double> cases[] = {{125e-6, 0.02}, {31.25e-6, 0.005}};
  for (const bool friction : {false, true}) {
    for (const auto& [ts, limit] : cases) {
      PlantParams p = nominal();
      if (!friction) p.Dm_Nms_rad = 0.0;
      Controller c = make_controller({"ttc_pid", {}, {}}, nominal(), ts);
      const Forms f = forms(nominal(), c.design());
      const int n = static_cast<int>(std::lround(0.06 / ts));
      const auto y = test::simulate_loop(
                         c, two_inertia_model(p, {}), [](double) { return 4.0; },
                         [](double) { return 0.0; }, n)
                         .channel("tau_s_Nm");
      const double e = test::nrmse(y, test::step_response(f.closed, ts, n, 4.0));
      EXPECT_LT(e, limit) << "friction " << friction << " Ts " << ts;
      RecordProperty(
          std::string(friction ? "nrmse_A2_friction" : "nrmse_A2") + "_Ts_" + std::to_string(ts),
          std::to_string(e));
    }
  }
}

TEST(ControllerTtcPid, NamedSignalsAndAllocationFreeStep) {
  Controller c = make_controller({"ttc_pid", {}, {}}, nominal(), kTs);
  EXPECT_GE(c.signal_index("loop_feedback"), 0);
  EXPECT_GE(c.signal_index("tau_dm_hat_Nm"), 0);
  const test::StepProbe probe = test::probe_steps(c);
  EXPECT_EQ(probe.allocations, 0u);
  EXPECT_TRUE(std::isfinite(probe.sum));
}

}  // namespace
}  // namespace jointrig
