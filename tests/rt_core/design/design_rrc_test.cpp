#include "rt_core/design/design_rrc.hpp"

#include <gtest/gtest.h>

#include <cmath>

#include "rigs/profile/profile.hpp"
#include "rt_core/controllers/controller.hpp"

namespace jointrig {
namespace {

PlantParams nominal() {
  return load_profile("default").plant;
}

// Table 2.2 on the default profile (K_en = 2592 N m/rad), within 2 %. The table's row label of
// the 0.034 is "K_vf": it is the torque proportional gain K_pf (MISPRINTS.md).
TEST(DesignRrc, ReproducesTable22) {
  const PlantParams p = nominal();
  const Design d = design_controller({"rrc_ltc", {}, {}}, p);
  EXPECT_NEAR(d.gain("alpha"), 11.18, 0.02 * 11.18);
  EXPECT_NEAR(d.gain("K_vf"), 0.029, 0.02 * 0.029);
  EXPECT_NEAR(d.gain("K_pf"), 0.034, 0.02 * 0.034);
  EXPECT_NEAR(d.gain("K_if"), 3.30, 0.02 * 3.30);
  EXPECT_DOUBLE_EQ(d.gain("Ken_Nm_rad"), 2592.0);
  EXPECT_DOUBLE_EQ(d.gain("g_dm_rad_s"), 628.0);
  auto freq = [&](const std::string& name) {
    for (const auto& [k, v] : d.frequencies) {
      if (k == name) return v;
    }
    ADD_FAILURE() << "no " << name;
    return 0.0;
  };
  EXPECT_NEAR(freq("H_r"), 2.20, 0.02 * 2.20);
  EXPECT_NEAR(freq("tau_c_s"), 5.0 * std::sqrt(2.0) / 312.62, 1e-3 * 0.0226);
  EXPECT_NEAR(freq("omega_r1_rad_s"), 67.50, 0.001 * 67.50);
  EXPECT_NEAR(freq("omega_r2_rad_s"), 357.96, 0.001 * 357.96);
}

// The designed loop has the binomial polynomial: (2.34) evaluated here from the gains equals
// (s + p)^5 with p = omega_ar / sqrt(2), so gamma = 2.5, 2, 2, 2.5 and tau_c = a_1/a_0 =
// 5 sqrt(2) / omega_ar.
TEST(DesignRrc, CharacteristicPolynomialIsBinomial) {
  const PlantParams p = nominal();
  const double ken = p.Ke_Nm_rad;
  const RrcLtcDesign g = design_rrc_ltc(p, ken);
  const double jm = p.Jm_kgm2, jl = p.Jl_kgm2, ks = p.Ks_Nm_rad, rg = p.Rg, kt = p.Kt_Nm_A;
  const double w_ar2 = (ken + ks) / jl, w_ae2 = ken / jl;  // (2.36), (2.37)
  const double a4 = kt * g.K_vf * g.alpha / jm;            // (2.34)
  const double a3 = w_ar2 + ks * g.alpha / (jm * rg * rg);
  const double a2 = w_ar2 * a4;
  const double a1 = w_ae2 * ks * g.alpha * (kt * g.K_pf + 1.0 / rg) / (jm * rg);
  const double a0 = w_ae2 * ks * kt * g.K_if * g.alpha / (jm * rg);
  const double q = std::sqrt(w_ar2 / 2.0);
  const double binomial[6] = {
      std::pow(q, 5), 5 * std::pow(q, 4), 10 * std::pow(q, 3), 10 * q * q, 5 * q, 1.0};
  const double a[6] = {a0, a1, a2, a3, a4, 1.0};
  for (int i = 0; i < 6; ++i) {
    EXPECT_NEAR(a[i], binomial[i], 1e-12 * binomial[i]) << i;
    EXPECT_NEAR(g.a[i], binomial[i], 1e-12 * binomial[i]) << i;
  }
  EXPECT_NEAR(a1 * a1 / (a0 * a2), 2.5, 1e-12);
  EXPECT_NEAR(a2 * a2 / (a1 * a3), 2.0, 1e-12);
  EXPECT_NEAR(a3 * a3 / (a2 * a4), 2.0, 1e-12);
  EXPECT_NEAR(a4 * a4 / (a3 * 1.0), 2.5, 1e-12);
  EXPECT_NEAR(a1 / a0, g.tau_c_s, 1e-12 * g.tau_c_s);
}

// (2.48) is omega_r2^RRC / omega_ar of (2.45)-(2.46) with the designed alpha; (2.51) is the
// steady-state back-forward drivability -K_if / (R_g K_vf) of the loop (see MISPRINTS.md on
// (2.49)); both hold for other stability indices too.
TEST(DesignRrc, ResonanceRatioAndSteadyStateDrivabilityMatch248And251) {
  const PlantParams p = nominal();
  for (const StabilityIndices gamma : {StabilityIndices{}, StabilityIndices{2.2, 2.5, 1.8, 3.0}}) {
    const RrcLtcDesign g = design_rrc_ltc(p, p.Ke_Nm_rad, gamma);
    const double w_ar = std::sqrt((p.Ke_Nm_rad + p.Ks_Nm_rad) / p.Jl_kgm2);
    EXPECT_NEAR(g.H_r, g.omega_r2_rrc_rad_s / w_ar, 1e-12 * g.H_r);
    const double lhs = -g.K_if / (p.Rg * g.K_vf);
    const double rhs = -1.0 / p.Jl_kgm2 /
                       (gamma.gamma1 * gamma.gamma2 * gamma.gamma2 * gamma.gamma3) *
                       std::pow(p.Ke_Nm_rad + p.Ks_Nm_rad, 2) / (p.Ke_Nm_rad * p.Ks_Nm_rad);
    EXPECT_NEAR(lhs, rhs, 1e-12 * std::abs(rhs));
  }
}

TEST(DesignRrc, KenOptionAndBadInput) {
  const PlantParams p = nominal();
  const Design stiff = design_controller({"rrc_ltc", {{"Ken_Nm_rad", 2.0 * 2592.0}}, {}}, p);
  EXPECT_DOUBLE_EQ(stiff.gain("Ken_Nm_rad"), 2.0 * 2592.0);
  EXPECT_NE(stiff.gain("alpha"), design_controller({"rrc_ltc", {}, {}}, p).gain("alpha"));
  try {
    (void)design_controller({"rrc_ltc", {{"Ken_Nm_rad", -1.0}}, {}}, p);
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("Ken_Nm_rad"), std::string::npos) << e.what();
  }
  try {
    (void)design_rrc_ltc(p, 2592.0, {2.5, 2.0, 2.0, 0.0});
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("rrc_ltc.gamma4"), std::string::npos) << e.what();
  }
  try {
    (void)design_rrc_ltc(p, 2592.0, {2.5, 2.0, 0.5, 1.5});  // gamma3 gamma4 < 1: alpha < 0
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("rrc_ltc.alpha"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace jointrig
