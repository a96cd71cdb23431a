#include "rt_core/blocks/ttc_pid.hpp"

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

TEST(TtcPid, TransferFunctionIsPidWithPseudoDifferentiator) {
  const TtcPid::Params prm{-0.0013, 12.5, 5.2e-4, 1400.0};
  const StateSpace m = TtcPid::model(prm);
  for (const double w : test::logspace(1.0, 1e5, 50)) {
    const cd s(0.0, w);
    const cd expected = prm.K_p + prm.K_i / s + prm.K_d * prm.g_pd_rad_s * s / (s + prm.g_pd_rad_s);
    EXPECT_LT(std::abs(m.evaluate(s)(0, 0) - expected), 1e-9 * std::abs(expected)) << w;
  }
}

// On the joint without friction (the MNC's plant) the loop is (A.2)-(A.3), and with the gains of
// (A.5)-(A.9) its poles are the requested ones.
TEST(TtcPid, ClosedLoopIsA2A3) {
  PlantParams p = nominal();
  p.Dm_Nms_rad = 0.0;
  for (const auto& poles : {std::vector<double>{350, 350, 350, 350}, {120, 300, 500, 900}}) {
    const TtcPidDesign g = design_ttc_pid(p, poles);
    Diagram d = test::plant_diagram(two_inertia_model(p, {}), {"ref", "tau_ext_in_Nm"});
    d.sum("error_Nm", {{1.0, "ref"}, {-1.0, "tau_s_Nm"}});
    d.block("ttc", TtcPid::model({g.K_p, g.K_i, g.K_d, g.g_pd_rad_s}), {"error_Nm"}, {"iq_ref_A"});
    d.output("tau_s_Nm");
    const StateSpace cl = d.linear_model();

    const double jm = p.Jm_kgm2, jl = p.Jl_kgm2, ks = p.Ks_Nm_rad, rg = p.Rg, kt = p.Kt_Nm_A;
    const double c = ks * kt / (jm * rg);
    const double wr2 = ks * (1.0 / (jm * rg * rg) + 1.0 / jl);
    const double gp = g.g_pd_rad_s;
    const test::Poly num{c * g.K_i * gp, c * (g.K_p * gp + g.K_i), c * (g.K_d * gp + g.K_p)};
    const test::Poly den{c * g.K_i * gp, c * g.K_p * gp + c * g.K_i + gp * wr2,
                         c * g.K_p + c * g.K_d * gp + wr2, gp, 1.0};  // (A.3)
    const test::TransferFunction a2{num, den};                        // (A.2)
    for (const double w : test::logspace(1.0, 1e4, 50)) {
      const auto h = cl.frequency_response(w)(0, 0);
      EXPECT_LT(std::abs(h - a2.at_omega(w)), 1e-9 * std::abs(a2.at_omega(w))) << w;
    }
    const test::Poly placed = test::poly_from_poles(poles);
    for (int i = 0; i < 4; ++i) EXPECT_NEAR(den[i], placed[i], 1e-9 * placed[i]) << i;
  }
}

// A constant error E: y = K_p E + K_i E t + K_d g E e^{-g t}, exact at the samples.
TEST(TtcPid, StepFollowsClosedFormForConstantError) {
  const TtcPid::Params prm{-0.0013, 12.5, 5.2e-4, 1400.0};
  TtcPid pid(prm, kTs);
  const double e = 0.8;
  for (int k = 0; k < 200; ++k) {
    const double t = k * kTs;
    const double expected = prm.K_p * e + prm.K_i * e * t +
                            prm.K_d * prm.g_pd_rad_s * e * std::exp(-prm.g_pd_rad_s * t);
    EXPECT_NEAR(pid.step(e), expected, 1e-12) << k;
  }
}

TEST(TtcPid, StepDoesNotAllocate) {
  TtcPid pid({-0.0013, 12.5, 5.2e-4, 1400.0}, kTs);
  test::AllocationGuard guard;
  double sum = 0.0;
  for (int k = 0; k < 100; ++k) sum += pid.step(0.01 * k);
  EXPECT_EQ(guard.allocations(), 0u);
  EXPECT_TRUE(std::isfinite(sum));
}

TEST(TtcPid, InvalidParamsNameTheField) {
  try {
    TtcPid pid({0.0, 12.5, 5.2e-4, -1.0}, kTs);
    FAIL() << "expected an exception";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("ttc_pid.g_pd_rad_s"), std::string::npos) << e.what();
  }
  EXPECT_THROW(TtcPid({0.0, 0.0, 5.2e-4, 1400.0}, kTs), std::invalid_argument);
}

}  // namespace
}  // namespace jointrig
