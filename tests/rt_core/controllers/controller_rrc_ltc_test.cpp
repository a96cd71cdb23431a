// The rrc_ltc controller (Fig. 2.13) against the closed forms (2.33)-(2.34), the open loop
// (2.52)-(2.57) and the back-forward drivability (2.49), built here from the printed coefficient
// formulas with the designed gains.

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

struct Coefficients {
  double a0, a1, a2, a3, a4;  // (2.34); also d_1..d_4, n_0 of (2.53)-(2.57)
};

Coefficients coefficients(const PlantParams& p, const Design& d) {
  const double jm = p.Jm_kgm2, jl = p.Jl_kgm2, ks = p.Ks_Nm_rad, rg = p.Rg, kt = p.Kt_Nm_A;
  const double ke = d.gain("Ken_Nm_rad");
  const double w_ar2 = (ke + ks) / jl;  // (2.36)
  const double w_ae2 = ke / jl;         // (2.37)
  const double al = d.gain("alpha"), kvf = d.gain("K_vf"), kpf = d.gain("K_pf");
  const double kif = d.gain("K_if");
  return {w_ae2 * ks * kt * kif * al / (jm * rg),
          w_ae2 * ks * al * (kt * kpf + 1.0 / rg) / (jm * rg), w_ar2 * kt * kvf * al / jm,
          w_ar2 + ks * al / (jm * rg * rg), kt * kvf * al / jm};
}

test::TransferFunction closed_form(const Coefficients& c) {  // (2.33)-(2.35)
  return {{c.a0}, {c.a0, c.a1, c.a2, c.a3, c.a4, 1.0}};
}

// With the bilateral environment K_e = K_en on the friction-free joint (the MNC's plant): the
// command response is (2.33)-(2.34) and, cut at "loop_feedback", the open loop is (2.52)-(2.57),
// whose denominator lacks d_0.
TEST(ControllerRrcLtc, LinearLoopIs233And252) {
  PlantParams p = nominal();
  p.Dm_Nms_rad = 0.0;
  const Controller c = make_controller({"rrc_ltc", {}, {}}, p, kTs);
  const Coefficients k = coefficients(p, c.design());
  PlantModelOptions o;
  o.Ke_Nm_rad = p.Ke_Nm_rad;
  const Diagram cl = close_loop(c.diagram(), two_inertia_model(p, o), {"plant.tau_ext_Nm"});
  const StateSpace m = cl.linear_model();
  const StateSpace open = test::cut_at(cl, "ctrl.loop_feedback").linear_model();
  const test::TransferFunction g_cl = closed_form(k);
  const test::TransferFunction g_op{{k.a0}, {0.0, k.a1, k.a2, k.a3, k.a4, 1.0}};  // (2.52)
  for (const double w : test::logspace(1.0, 1e4, 50)) {
    const cd h = m.frequency_response(w)(0, 0);
    EXPECT_LT(std::abs(h - g_cl.at_omega(w)), 1e-9 * std::abs(g_cl.at_omega(w))) << w;
    const cd o_h = open.frequency_response(w)(0, 0);
    EXPECT_LT(std::abs(o_h - g_op.at_omega(w)), 1e-9 * std::abs(g_op.at_omega(w))) << w;
  }
}

// Back-forward drivability a_l / tau_l^ext without environment (tau_l^ext an input). It is (2.49)
// with K_t K_vf alpha / J_m as the denominator's s^2 coefficient; the printed (2.49) has
// K_t K_vf / J_m there, which the loop does not give (MISPRINTS.md).
TEST(ControllerRrcLtc, BackForwardDrivabilityIsCorrected249) {
  PlantParams p = nominal();
  p.Dm_Nms_rad = 0.0;
  const Controller c = make_controller({"rrc_ltc", {}, {}}, p, kTs);
  const Design& d = c.design();
  const StateSpace m =
      close_loop(c.diagram(), two_inertia_model(p, {}), {"plant.a_l_rad_s2"}).linear_model();
  const double jm = p.Jm_kgm2, jl = p.Jl_kgm2, ks = p.Ks_Nm_rad, rg = p.Rg, kt = p.Kt_Nm_A;
  const double al = d.gain("alpha"), kvf = d.gain("K_vf"), kpf = d.gain("K_pf");
  const double kif = d.gain("K_if");
  const test::Poly num{ks * kt * kif * al / (jm * rg),
                       ks * al / (jm * rg * rg) + ks * kt * kpf * al / (jm * rg),
                       kt * kvf * al / jm, 1.0};
  auto g_bf = [&](double s2_coefficient) {
    const test::Poly den{ks * kt * kvf * al / (jm * jl), ks / jl + ks * al / (jm * rg * rg),
                         s2_coefficient, 1.0};
    return test::TransferFunction{{-num[0] / jl, -num[1] / jl, -num[2] / jl, -num[3] / jl}, den};
  };
  const auto corrected = g_bf(kt * kvf * al / jm);
  const auto printed = g_bf(kt * kvf / jm);
  double printed_error = 0.0;
  for (const double w : test::logspace(1.0, 1e4, 50)) {
    const cd h = m.frequency_response(w)(0, 1);
    EXPECT_LT(std::abs(h - corrected.at_omega(w)), 1e-9 * std::abs(corrected.at_omega(w))) << w;
    printed_error = std::max(printed_error, std::abs(h - printed.at_omega(w)) / std::abs(h));
  }
  EXPECT_GT(printed_error, 0.1);
  // Steady state (2.51): -K_if / (R_g K_vf); at 0.01 rad/s the response is within 1e-4 of it
  // (nearer to s = 0 the free joint's rigid-body pole makes the evaluation ill-conditioned).
  EXPECT_NEAR(m.frequency_response(0.01)(0, 1).real(), -kif / (rg * kvf), 1e-4 * kif / (rg * kvf));
}

// Time domain at Ts = 125 us against the exact step response of (2.33)-(2.34): bilateral
// K_e = K_en, 1 N m command.
TEST(ControllerRrcLtc, StepResponseMatches233) {
  for (const bool friction : {false, true}) {
    PlantParams p = nominal();
    if (!friction) p.Dm_Nms_rad = 0.0;
    Controller c = make_controller({"rrc_ltc", {}, {}}, nominal(), kTs);
    const Coefficients k = coefficients(nominal(), c.design());
    PlantModelOptions o;
    o.Ke_Nm_rad = p.Ke_Nm_rad;
    const int n = 960;  // 120 ms
    const auto y =
        test::simulate_loop(
            c, two_inertia_model(p, o), [](double) { return 1.0; }, [](double) { return 0.0; }, n)
            .channel("tau_ext_Nm");
    const double e = test::nrmse(y, test::step_response(closed_form(k), kTs, n));
    EXPECT_LT(e, 0.01) << "friction " << friction;
    RecordProperty(friction ? "nrmse_233_friction" : "nrmse_233", std::to_string(e));
  }
}

TEST(ControllerRrcLtc, NamedSignalsAndAllocationFreeStep) {
  Controller c = make_controller({"rrc_ltc", {}, {}}, nominal(), kTs);
  for (const char* name : {"tau_ext_hat_Nm", "loop_feedback", "tau_dm_hat_Nm", "iq_tilde_A"}) {
    EXPECT_GE(c.signal_index(name), 0) << name;
  }
  const test::StepProbe probe = test::probe_steps(c);
  EXPECT_EQ(probe.allocations, 0u);
  EXPECT_TRUE(std::isfinite(probe.sum));
}

}  // namespace
}  // namespace jointrig
