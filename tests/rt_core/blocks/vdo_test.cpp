#include "rt_core/blocks/vdo.hpp"

#include <gtest/gtest.h>

#include <cmath>

#include "rigs/profile/profile.hpp"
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
Vdo::Params params(const PlantParams& p) {
  return {350.0, p.Ks_Nm_rad, p.Jl_kgm2, p.Rg};
}

// (3.11): the output has the feedthrough 1/R_g from omega_m and none from tau_s.
TEST(Vdo, FeedthroughIsDdl) {
  const PlantParams p = nominal();
  const StateSpace m = Vdo::model(params(p));
  EXPECT_DOUBLE_EQ(m.D(0, 0), 1.0 / p.Rg);
  EXPECT_DOUBLE_EQ(m.D(0, 1), 0.0);
}

// (A.4) on the joint: omega_s_hat - omega_s = -s/J_ln (s + 3 g)/(s + g)^3 tau_l^ext, and the
// motor current leaves no error (the estimate equals the true twist rate).
TEST(Vdo, EstimationErrorIsA4) {
  const PlantParams p = nominal();
  const Vdo::Params vp = params(p);
  // With motor friction: the VDO takes omega_m as an input, so the motor side must not matter.
  Diagram d = test::plant_diagram(two_inertia_model(p, {}));
  d.block("vdo", Vdo::model(vp), {"omega_m_rad_s", "tau_s_Nm"}, {"omega_s_hat_rad_s"});
  d.sum("omega_s_rad_s", {{1.0 / p.Rg, "omega_m_rad_s"}, {-1.0, "omega_l_rad_s"}});
  d.sum("error_rad_s", {{1.0, "omega_s_hat_rad_s"}, {-1.0, "omega_s_rad_s"}});
  d.output("error_rad_s").output("omega_m_rad_s");
  const StateSpace cl = d.linear_model();
  const double g = vp.g_dl_rad_s;
  for (const double w : test::logspace(1.0, 1e4, 40)) {
    const cd s(0.0, w);
    const auto h = cl.evaluate(s);
    const cd a4 = -s / p.Jl_kgm2 * (s + 3.0 * g) / std::pow(s + g, 3);  // (A.4)
    EXPECT_LT(std::abs(h(0, 1) - a4), 1e-9 * std::abs(a4)) << w;
    // From the current the error is zero: below rounding of omega_m / R_g - omega_l_hat.
    EXPECT_LT(std::abs(h(0, 0)), 1e-12 * std::abs(h(1, 0)) / p.Rg) << w;
  }
}

// step() with omega_m = W constant and tau_s = 0: omega_s_hat = W/R_g e^{-gt}(1 + gt - (gt)^2),
// from omega_s_hat / omega_m = s^2 (s + 3g) / (R_g (s + g)^3); exact at the samples.
TEST(Vdo, StepFollowsClosedFormForConstantVelocity) {
  const PlantParams p = nominal();
  const Vdo::Params vp = params(p);
  const double g = vp.g_dl_rad_s;
  Vdo vdo(vp, kTs);
  const double W = 20.0;
  for (int k = 0; k < 800; ++k) {
    const double gt = g * k * kTs;
    const double expected = W / p.Rg * std::exp(-gt) * (1.0 + gt - gt * gt);
    EXPECT_NEAR(vdo.step(W, 0.0), expected, 1e-10 * W) << k;
  }
}

TEST(Vdo, StepDoesNotAllocate) {
  Vdo vdo(params(nominal()), kTs);
  test::AllocationGuard guard;
  double sum = 0.0;
  for (int k = 0; k < 100; ++k) sum += vdo.step(0.1 * k, 1.0);
  EXPECT_EQ(guard.allocations(), 0u);
  EXPECT_TRUE(std::isfinite(sum));
}

TEST(Vdo, InvalidParamsNameTheField) {
  const PlantParams p = nominal();
  try {
    Vdo vdo({350.0, p.Ks_Nm_rad, -0.1, p.Rg}, kTs);
    FAIL() << "expected an exception";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("vdo.Jl_kgm2"), std::string::npos) << e.what();
  }
  EXPECT_THROW(Vdo({INFINITY, p.Ks_Nm_rad, p.Jl_kgm2, p.Rg}, kTs), std::invalid_argument);
}

}  // namespace
}  // namespace jointrig
