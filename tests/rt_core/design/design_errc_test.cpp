#include "rt_core/design/design_errc.hpp"

#include <gtest/gtest.h>

#include <cmath>

#include "rigs/profile/profile.hpp"
#include "rt_core/linear/diagram.hpp"
#include "tests/support/two_spring.hpp"

namespace jointrig {
namespace {

PlantParams plant() {
  return load_profile("default").plant;
}

// Relative tolerance for the printed tables: their last printed digit, about 0.1 %.
void expect_printed(double value, double printed, const char* what) {
  EXPECT_NEAR(value, printed, 1e-3 * std::abs(printed)) << what;
}

// Table 4.3 on the default profile (K_en = 2592 N m / rad), binomial design.
TEST(DesignErrc, ReproducesTable4_3) {
  const PlantParams p = plant();
  const Errc::Params g = design_errc(p, p.Ke_Nm_rad);
  const ErrcFrequencies f = errc_frequencies(p, p.Ke_Nm_rad, g);
  expect_printed(g.beta, 0.824, "beta");
  expect_printed(g.Kp, 2.493, "K_p");
  expect_printed(g.Ki, 80.541, "K_i");
  expect_printed(f.omega_ae_rad_s, 129.23, "omega_ae");
  expect_printed(f.omega_re_plant_rad_s, 312.62, "omega_re (plant, Table 4.3)");
  expect_printed(f.omega_re_errc_rad_s, 288.97, "omega_re^ERRC (Table 5.1)");
  EXPECT_NEAR(f.H_r, std::sqrt(5.0), 1e-12);              // (4.18)
  EXPECT_NEAR(f.tau_c_s, 4.0 / f.omega_ae_rad_s, 1e-12);  // (4.17), Table 4.3
}

// Table 5.1: the quadruple-root force impulse design has the values of the binomial ERRC, with
// K_v in the place of K_p and K_p in the place of K_i.
TEST(DesignErrc, ForceImpulseReproducesTable5_1) {
  const PlantParams p = plant();
  const ForceImpulse::Params g = design_force_impulse(p, p.Ke_Nm_rad);
  expect_printed(g.beta, 0.824, "beta");
  expect_printed(g.Kv, 2.493, "K_v");
  expect_printed(g.Kp, 80.54, "K_p");
  EXPECT_NEAR(g.Kp, p.Rg / (4.0 * p.Jl_kgm2), 1e-12);                                 // (5.6)
  EXPECT_NEAR(g.Kv, p.Rg / p.Ke_Nm_rad * std::sqrt(p.Ke_Nm_rad / p.Jl_kgm2), 1e-12);  // (5.7)
}

TEST(DesignErrc, BinomialIndicesGiveTheClosedForms4_13To4_15) {
  const PlantParams p = plant();
  for (const double ken : {186.0, 1579.0, 2592.0, 7896.0}) {
    const Errc::Params general = design_errc(p, ken);
    const Errc::Params closed = design_errc_binomial(p, ken);
    EXPECT_NEAR(general.beta, closed.beta, 1e-12 * closed.beta) << ken;
    EXPECT_NEAR(general.Kp, closed.Kp, 1e-12 * closed.Kp) << ken;
    EXPECT_NEAR(general.Ki, closed.Ki, 1e-12 * closed.Ki) << ken;
  }
  // The rounded indices of the text (2.667, 2.25, 2.667) change beta in the fourth digit only.
  const Errc::Params rounded = design_errc(p, 2592.0, {2.667, 2.25, 2.667});
  EXPECT_NEAR(rounded.beta, design_errc_binomial(p, 2592.0).beta, 5e-4);
}

// For arbitrary indices, the loop of Fig. 4.14 (Errc block and the two-spring system) has the
// characteristic polynomial whose stability indices a_i^2 / (a_{i-1} a_{i+1}) are the requested
// ones, whose tau_c = a1 / a0 is (4.17) and whose resonance ratio is (4.12).
TEST(DesignErrc, GeneralIndicesArePlacedInTheLoop) {
  const PlantParams p = plant();
  const double ken = p.Ke_Nm_rad;
  const StabilityIndices gamma{2.5, 2.0, 3.0};
  const Errc::Params g = design_errc(p, ken, gamma);
  Diagram d;
  d.input("tau_cmd");
  d.block("errc", Errc::model(g), {"tau_cmd", "tau_s", "tau_s", "omega_l"}, {"omega_m"});
  d.block("plant", test::two_spring_model(p, ken), {"omega_m"}, {"tau_s", "omega_l", "tau_ext"});
  d.output("tau_s");
  const std::vector<double> a = test::characteristic_polynomial(d.linear_model());
  ASSERT_EQ(a.size(), 5u);
  EXPECT_NEAR(a[1] * a[1] / (a[0] * a[2]), gamma.gamma1, 1e-6);
  EXPECT_NEAR(a[2] * a[2] / (a[1] * a[3]), gamma.gamma2, 1e-6);
  EXPECT_NEAR(a[3] * a[3] / (a[2] * a[4]), gamma.gamma3, 1e-6);
  const ErrcFrequencies f = errc_frequencies(p, ken, g);
  EXPECT_NEAR(a[1] / a[0], gamma.gamma1 * std::sqrt(gamma.gamma2) / f.omega_ae_rad_s,
              1e-9);  // (4.17)
  EXPECT_NEAR(f.H_r, std::sqrt((gamma.gamma1 * gamma.gamma2 - 1.0) * gamma.gamma3 / gamma.gamma1),
              1e-12);  // (4.12)
  EXPECT_NEAR(f.tau_c_s, a[1] / a[0], 1e-9);
}

// The formulas as printed do not give Table 4.3 (see rt_core/MISPRINTS.md); the corrected ones
// above do. Printed: (4.9) beta = (K_en g1 g2 g3 - g3 - g1) / (K_sn g1),
// (4.11) K_p = R_g / K_sn sqrt(g2 g3) omega_ae / beta, (4.15) K_p = sqrt(K_en R_g / (J_ln K_en)).
TEST(DesignErrc, PrintedFormulasMissTable4_3) {
  const PlantParams p = plant();
  const double g1 = 8.0 / 3.0, g2 = 9.0 / 4.0, g3 = 8.0 / 3.0, ken = p.Ke_Nm_rad;
  const double w_ae = std::sqrt(ken / p.Jl_kgm2);
  const double beta_printed = (ken * g1 * g2 * g3 - g3 - g1) / (p.Ks_Nm_rad * g1);
  const double kp_printed = p.Rg / p.Ks_Nm_rad * std::sqrt(g2 * g3) * w_ae / 0.824;
  const double kp_4_15_printed = std::sqrt(ken * p.Rg / (p.Jl_kgm2 * ken));
  EXPECT_GT(std::abs(beta_printed - 0.824), 0.1);
  EXPECT_GT(std::abs(kp_printed - 2.493), 0.1);
  EXPECT_GT(std::abs(kp_4_15_printed - 2.493), 0.1);
}

TEST(DesignErrc, BadInputNamesTheField) {
  const PlantParams p = plant();
  auto message = [](auto f) {
    try {
      f();
    } catch (const std::invalid_argument& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  EXPECT_NE(message([&] { (void)design_errc(p, -1.0); }).find("errc.Ken_Nm_rad"),
            std::string::npos);
  EXPECT_NE(message([&] {
              (void)design_errc(p, 2592.0, {1.0, 1.0, 1.0});
            }).find("errc.gamma"),
            std::string::npos);
  EXPECT_NE(message([&] {
              (void)design_errc(p, 2592.0, {0.0, 2.25, 2.667});
            }).find("errc.gamma1"),
            std::string::npos);
  EXPECT_NE(message([&] { (void)design_force_impulse(p, 0.0); }).find("force_impulse.Ken_Nm_rad"),
            std::string::npos);
}

}  // namespace
}  // namespace jointrig
