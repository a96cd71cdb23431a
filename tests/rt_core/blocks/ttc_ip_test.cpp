#include "rt_core/blocks/ttc_ip.hpp"

#include <gtest/gtest.h>

#include <cmath>

#include "rigs/profile/profile.hpp"
#include "rt_core/design/design_ttc.hpp"
#include "rt_core/linear/plant_model.hpp"
#include "tests/support/alloc_counter.hpp"
#include "tests/support/diagram_tools.hpp"
#include "tests/support/transfer_function.hpp"

namespace jointrig {
namespace {

constexpr double kTs = 125e-6;
using cd = std::complex<double>;

PlantParams nominal() {
  return load_profile("default").plant;
}

// The derived law (ttc_ip.hpp) on the joint without friction (the plant the MNC leaves) and with
// the true omega_s = omega_m / R_g - omega_l (ideal VDO): the closed loop is (3.12)-(3.17).
TEST(TtcIp, ClosedLoopIsEquations312To317) {
  PlantParams p = nominal();
  p.Dm_Nms_rad = 0.0;
  for (const auto& poles : {std::vector<double>{350, 350, 350}, {150, 400, 900}}) {
    const TtcIpDesign g = design_ttc_ip(p, poles);
    Diagram d = test::plant_diagram(two_inertia_model(p, {}), {"ref", "tau_ext_in_Nm"});
    d.sum("omega_s_rad_s", {{1.0 / p.Rg, "omega_m_rad_s"}, {-1.0, "omega_l_rad_s"}});
    d.sum("error_Nm", {{1.0, "ref"}, {-1.0, "tau_s_Nm"}});
    d.block("ttc", TtcIp::model({g.K_i1, g.K_pt, g.f_s}), {"error_Nm", "tau_s_Nm", "omega_s_rad_s"},
            {"iq_ref_A"});
    d.output("tau_s_Nm");
    const StateSpace cl = d.linear_model();

    const double jm = p.Jm_kgm2, jl = p.Jl_kgm2, ks = p.Ks_Nm_rad, rg = p.Rg, kt = p.Kt_Nm_A;
    const double n0 = ks * kt * g.K_i1 / (jm * rg);                                  // (3.14)
    const double d2 = kt * g.f_s / (jm * rg);                                        // (3.15)
    const double d1 = ks * kt * g.K_pt / (jm * rg) + ks / jl + ks / (jm * rg * rg);  // (3.16)
    const double d0 = ks * kt * g.K_i1 / (jm * rg);                                  // (3.17)
    const test::TransferFunction g_tau{{n0}, {d0, d1, d2, 1.0}};                     // (3.12)
    const test::TransferFunction g_d{{0.0, ks / jl}, {d0, d1, d2, 1.0}};             // (3.13)
    // G_D vanishes like s at low frequency, where the diagram forms it as a difference of O(1)
    // internal signals: there the rounding floor is 1e-10 of its peak (about 0.5).
    const double g_d_floor = 1e-10 * std::abs(g_d.at_omega(350.0));
    for (const double w : test::logspace(1.0, 1e4, 50)) {
      const auto h = cl.frequency_response(w);
      EXPECT_LT(std::abs(h(0, 0) - g_tau.at_omega(w)), 1e-9 * std::abs(g_tau.at_omega(w))) << w;
      EXPECT_LT(std::abs(h(0, 1) - g_d.at_omega(w)), 1e-9 * std::abs(g_d.at_omega(w)) + g_d_floor)
          << w;
    }
    // And the poles are where (3.18) put them (distinct poles: a triple root is ill-conditioned).
    if (poles[0] != poles[1]) {
      const test::Poly placed = test::poly_from_poles(poles);
      const test::Poly got{d0, d1, d2, 1.0};
      for (int i = 0; i < 3; ++i) EXPECT_NEAR(got[i], placed[i], 1e-12 * placed[i]) << i;
    }
  }
}

// Constant inputs are exact at the samples: y = K_i1 e t - K_pt tau_s - f_s omega_s.
TEST(TtcIp, StepIsIPLawWithVelocityFeedback) {
  const TtcIp::Params prm{50.0, 0.3, 15.0};
  TtcIp ttc(prm, kTs);
  for (int k = 0; k < 100; ++k) {
    const double expected = prm.K_i1 * 0.5 * k * kTs - prm.K_pt * 2.0 - prm.f_s * 0.01;
    EXPECT_NEAR(ttc.step(0.5, 2.0, 0.01), expected, 1e-12) << k;
  }
}

TEST(TtcIp, StepDoesNotAllocate) {
  TtcIp ttc({50.0, 0.3, 15.0}, kTs);
  test::AllocationGuard guard;
  double sum = 0.0;
  for (int k = 0; k < 100; ++k) sum += ttc.step(0.1, 0.2 * k, 0.01);
  EXPECT_EQ(guard.allocations(), 0u);
  EXPECT_TRUE(std::isfinite(sum));
}

TEST(TtcIp, InvalidParamsNameTheField) {
  try {
    TtcIp ttc({50.0, NAN, 15.0}, kTs);
    FAIL() << "expected an exception";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("ttc_ip.K_pt"), std::string::npos) << e.what();
  }
  EXPECT_THROW(TtcIp({0.0, 0.3, 15.0}, kTs), std::invalid_argument);
  EXPECT_THROW(TtcIp({50.0, 0.3, -1.0}, kTs), std::invalid_argument);
}

}  // namespace
}  // namespace jointrig
