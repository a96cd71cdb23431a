#include "rt_core/blocks/errc.hpp"

#include <gtest/gtest.h>

#include <cmath>

#include "rigs/profile/profile.hpp"
#include "rt_core/design/design_errc.hpp"
#include "rt_core/linear/diagram.hpp"
#include "tests/support/alloc_counter.hpp"
#include "tests/support/two_spring.hpp"

namespace jointrig {
namespace {

constexpr double kTs = 125e-6;
const Errc::Params kParams{0.824, 2.493, 80.54, 50.0};

TEST(Errc, ModelIsIpControllerWithResonanceRatioGain) {
  const StateSpace m = Errc::model(kParams);
  const double b = kParams.beta;
  for (const double w : {1.0, 100.0, 10000.0}) {
    const std::complex<double> s(0.0, w);
    const auto h = m.frequency_response(w);
    EXPECT_LT(std::abs(h(0, 0) - b * kParams.Ki / s), 1e-9);       // K_i / s on tau_l^cmd
    EXPECT_LT(std::abs(h(0, 1) + b * kParams.Ki / s), 1e-9);       // ... minus tau_s
    EXPECT_LT(std::abs(h(0, 2) + b * kParams.Kp), 1e-12);          // -K_p tau_s
    EXPECT_LT(std::abs(h(0, 3) - (1.0 - b) * kParams.Rg), 1e-12);  // ERRC, Fig. 4.1
  }
}

// Fig. 4.14 with the two-spring system and an ideal velocity loop: tau_s / tau_l^cmd is (4.7),
// and with the binomial design (4.13)-(4.15) the external torque follows (4.16),
// tau_l^ext / tau_l^cmd = omega_ae^4 / (s + omega_ae)^4.
TEST(Errc, ClosedLoopOnTwoSpringSystemIs4_7And4_16) {
  const PlantParams plant = load_profile("default").plant;
  const double ke = plant.Ke_Nm_rad;
  const Errc::Params p = design_errc_binomial(plant, ke);
  Diagram d;
  d.input("tau_cmd");
  d.block("errc", Errc::model(p), {"tau_cmd", "tau_s", "tau_s", "omega_l"}, {"omega_m"});
  d.block("plant", test::two_spring_model(plant, ke), {"omega_m"}, {"tau_s", "omega_l", "tau_ext"});
  d.output("tau_s").output("tau_ext");
  const StateSpace loop = d.linear_model();
  const double c = plant.Ks_Nm_rad * p.beta / plant.Rg;
  const double wae2 = ke / plant.Jl_kgm2;
  const double wre2 = (ke + p.beta * plant.Ks_Nm_rad) / plant.Jl_kgm2;  // (4.5)
  const double wae = std::sqrt(wae2);
  for (const double w : {1.0, 60.0, 129.0, 300.0, 3000.0}) {
    const std::complex<double> s(0.0, w);
    const auto den = std::pow(s, 4) + c * p.Kp * std::pow(s, 3) + (wre2 + c * p.Ki) * s * s +
                     c * p.Kp * wae2 * s + c * p.Ki * wae2;  // (4.7)
    const auto g_tau = c * p.Ki * (s * s + wae2) / den;
    const auto g_ext = std::pow(wae, 4) / std::pow(s + wae, 4);  // (4.16)
    const auto h = loop.frequency_response(w);
    EXPECT_LT(std::abs(h(0, 0) - g_tau), 1e-9 * std::abs(g_tau)) << w;
    EXPECT_LT(std::abs(h(1, 0) - g_ext), 1e-6 * std::abs(g_ext)) << w;
  }
}

TEST(Errc, StepDoesNotAllocate) {
  Errc errc(kParams, kTs);
  test::AllocationGuard guard;
  double sum = 0.0;
  for (int k = 0; k < 100; ++k) sum += errc.step(1.0, 0.01 * k, 0.1);
  EXPECT_EQ(guard.allocations(), 0u);
  EXPECT_TRUE(std::isfinite(sum));
}

// Standalone step: the integral path accumulates Ts (tau_cmd - tau_s) per sample.
TEST(Errc, StepIntegratesTheTorqueError) {
  Errc errc(kParams, kTs);
  const double b = kParams.beta;
  for (int k = 0; k < 10; ++k) {
    const double expected = b * kParams.Ki * kTs * k * (2.0 - 0.5) - b * kParams.Kp * 0.5 +
                            (1.0 - b) * kParams.Rg * 0.2;
    EXPECT_NEAR(errc.step(2.0, 0.5, 0.2), expected, 1e-12) << k;
  }
}

TEST(Errc, InvalidParamsNameTheField) {
  try {
    Errc bad({0.0, 2.493, 80.54, 50.0}, kTs);
    FAIL() << "expected an exception";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("errc.beta"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace jointrig
