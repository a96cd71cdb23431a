#include "rt_core/blocks/lvob.hpp"

#include <gtest/gtest.h>

#include <cmath>

#include "rigs/profile/profile.hpp"
#include "rt_core/design/design_errc.hpp"
#include "tests/support/alloc_counter.hpp"

namespace jointrig {
namespace {

constexpr double kTs = 125e-6;
constexpr double kGwl = 628.0;

Lvob::Params params() {
  return design_lvob(load_profile("default").plant, kGwl);
}

// For inputs consistent with the spring, omega_l = omega_m / R_g - s tau_s / K_s, the estimate is
// F(s) omega_l with F = (-k2 K_s s - k3 K_s) / (s^3 + k1 s^2 - k2 K_s s - k3 K_s), which for the
// triple root at -g_wl is (3 g^2 s + g^3) / (s + g)^3.
TEST(Lvob, EstimateIsThirdOrderFilterOfTheLoadVelocity) {
  const Lvob::Params p = params();
  const StateSpace m = Lvob::model(p);
  for (const double w : {1.0, 50.0, 300.0, 628.0, 2000.0, 20000.0}) {
    const std::complex<double> s(0.0, w);
    const auto f = (3.0 * kGwl * kGwl * s + kGwl * kGwl * kGwl) / std::pow(s + kGwl, 3);
    const auto h = m.frequency_response(w);
    EXPECT_LT(std::abs(h(0, 0) * p.Rg - f), 1e-9) << w;                  // from omega_m
    EXPECT_LT(std::abs(h(0, 1) + s * f / p.Ks_Nm_rad), 1e-12 * w) << w;  // from tau_s
  }
}

TEST(Lvob, ErrorDynamicsHaveTripleRootAtMinusGwl) {
  for (const auto& z : Lvob::model(params()).poles()) {
    EXPECT_NEAR(z.real(), -kGwl, 1e-3 * kGwl);
    EXPECT_NEAR(z.imag(), 0.0, 1e-3 * kGwl);
  }
}

// Load turning at constant velocity with a constant torsion torque (the environment holds it):
// omega_m = R_g omega_l. The estimate, started from rest, converges to omega_l exactly (the
// inputs are constant, so the ZOH form is exact).
TEST(Lvob, ConvergesToConstantLoadVelocity) {
  const Lvob::Params p = params();
  Lvob lvob(p, kTs);
  const double omega_l = 0.8;
  double est = 0.0;
  for (int k = 0; k < 800; ++k) est = lvob.step(p.Rg * omega_l, 3.0);
  EXPECT_NEAR(est, omega_l, 1e-9);
}

TEST(Lvob, StepDoesNotAllocate) {
  Lvob lvob(params(), kTs);
  test::AllocationGuard guard;
  double sum = 0.0;
  for (int k = 0; k < 100; ++k) sum += lvob.step(0.1 * k, 1.0);
  EXPECT_EQ(guard.allocations(), 0u);
  EXPECT_TRUE(std::isfinite(sum));
}

TEST(Lvob, UnstableGainsNameTheField) {
  auto message = [](Lvob::Params p) {
    try {
      (void)Lvob::model(p);
    } catch (const std::invalid_argument& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  Lvob::Params p = params();
  p.k2 = -p.k2;
  EXPECT_NE(message(p).find("lvob.k2"), std::string::npos);
  p = params();
  p.k3 = 10.0 * p.k1_rad_s * p.k2;  // Routh: k1 (-k2) <= -k3
  EXPECT_NE(message(p).find("lvob.k3"), std::string::npos);
  p = params();
  p.Ks_Nm_rad = 0.0;
  EXPECT_NE(message(p).find("lvob.Ks_Nm_rad"), std::string::npos);
  EXPECT_THROW((void)design_lvob(load_profile("default").plant, 0.0), std::invalid_argument);
}

}  // namespace
}  // namespace jointrig
