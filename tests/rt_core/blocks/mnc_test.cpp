#include "rt_core/blocks/mnc.hpp"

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
Mnc::Params params(const PlantParams& p) {
  return {628.0, p.Kt_Nm_A, p.Jm_kgm2, p.Rg};
}

// (3.1), term by term: g/(s+g) (K_tn i_q - J_mn s omega_m - tau_s / R_g).
TEST(Mnc, TransferFunctionIsEquation31) {
  const PlantParams p = nominal();
  const Mnc::Params mp = params(p);
  const StateSpace m = Mnc::model(mp);
  const double g = mp.g_dm_rad_s;
  for (const double w : test::logspace(1.0, 1e5, 50)) {
    const cd s(0.0, w);
    const cd f = g / (s + g);
    const auto h = m.evaluate(s);
    const cd expected[3] = {f * p.Kt_Nm_A, -f * p.Jm_kgm2 * s, -f / p.Rg};
    for (int i = 0; i < 3; ++i) {
      EXPECT_LT(std::abs(h(0, i) - expected[i]), 1e-9 * std::abs(expected[i])) << w << " " << i;
    }
  }
}

// On the joint the MNC estimates the mismatching disturbance tau_dm = D_m omega_m of (2.9) only
// (not tau_s / R_g, unlike the DOB), and with the compensation i_q^ref = i_q' + tau_dm_hat / K_tn
// the back-forward drivability is (3.2)-(3.3).
TEST(Mnc, EstimatesFrictionOnlyAndGivesBackForwardDrivability32) {
  const PlantParams p = nominal();
  ASSERT_GT(p.Dm_Nms_rad, 0.0);
  const Mnc::Params mp = params(p);
  const double g = mp.g_dm_rad_s;
  Diagram d = test::plant_diagram(two_inertia_model(p, {}), {"tau_ext_in_Nm", "iq_prime_A"});
  d.block("mnc", Mnc::model(mp), {"iq_ref_A", "omega_m_rad_s", "tau_s_Nm"}, {"tau_dm_hat_Nm"});
  d.sum("iq_ref_A", {{1.0, "iq_prime_A"}, {1.0 / p.Kt_Nm_A, "tau_dm_hat_Nm"}});
  d.output("tau_dm_hat_Nm").output("omega_m_rad_s").output("a_l_rad_s2");
  const StateSpace cl = d.linear_model();  // inputs tau_ext_in_Nm, iq_prime_A

  const double jm = p.Jm_kgm2, jl = p.Jl_kgm2, ks = p.Ks_Nm_rad, rg = p.Rg, dm = p.Dm_Nms_rad;
  for (const double w : test::logspace(1.0, 1e4, 40)) {
    const cd s(0.0, w);
    const auto h = cl.evaluate(s);
    for (int in = 0; in < 2; ++in) {
      const cd friction = g / (s + g) * dm * h(1, in);
      EXPECT_LT(std::abs(h(0, in) - friction), 1e-9 * std::abs(friction)) << w;
    }
    const cd num = s * s * s + (g + dm / jm) * s * s + ks / (jm * rg * rg) * s +
                   ks * g / (jm * rg * rg);  // (3.2)
    const cd den = s * s * s + (g + dm / jm) * s * s + ks * (1.0 / (jm * rg * rg) + 1.0 / jl) * s +
                   ks * (1.0 / (jm * rg * rg) + 1.0 / jl) * g + ks * dm / (jm * jl);  // (3.3)
    const cd g_bf = -1.0 / jl * num / den;
    EXPECT_LT(std::abs(h(2, 0) - g_bf), 1e-9 * std::abs(g_bf)) << w;
  }
}

// Locked rotor, constant i_q and tau_s: tau_dm_hat = (K_tn i_q - tau_s / R_g)(1 - e^{-g t}).
TEST(Mnc, StepFollowsFirstOrderLagOnLockedRotor) {
  const PlantParams p = nominal();
  const Mnc::Params mp = params(p);
  Mnc mnc(mp, kTs);
  const double iq = 2.0;
  const double tau_s = 30.0;
  const double dist = p.Kt_Nm_A * iq - tau_s / p.Rg;
  for (int k = 0; k < 400; ++k) {
    const double expected = dist * (1.0 - std::exp(-mp.g_dm_rad_s * k * kTs));
    EXPECT_NEAR(mnc.step(iq, 0.0, tau_s), expected, 1e-9 * std::abs(dist)) << k;
  }
}

TEST(Mnc, StepDoesNotAllocate) {
  Mnc mnc(params(nominal()), kTs);
  test::AllocationGuard guard;
  double sum = 0.0;
  for (int k = 0; k < 100; ++k) sum += mnc.step(1.0, 0.1 * k, 2.0);
  EXPECT_EQ(guard.allocations(), 0u);
  EXPECT_TRUE(std::isfinite(sum));
}

TEST(Mnc, InvalidParamsNameTheField) {
  const PlantParams p = nominal();
  try {
    Mnc mnc({628.0, p.Kt_Nm_A, p.Jm_kgm2, -50.0}, kTs);
    FAIL() << "expected an exception";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("mnc.Rg"), std::string::npos) << e.what();
  }
  try {
    Mnc mnc({0.0, p.Kt_Nm_A, p.Jm_kgm2, p.Rg}, kTs);
    FAIL() << "expected an exception";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("mnc.g_dm_rad_s"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace jointrig
