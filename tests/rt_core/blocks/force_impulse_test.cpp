#include "rt_core/blocks/force_impulse.hpp"

#include <gtest/gtest.h>

#include <cmath>

#include "rigs/profile/profile.hpp"
#include "rt_core/blocks/integrator.hpp"
#include "rt_core/design/design_errc.hpp"
#include "rt_core/linear/diagram.hpp"
#include "tests/support/alloc_counter.hpp"
#include "tests/support/two_spring.hpp"

namespace jointrig {
namespace {

constexpr double kTs = 125e-6;
const ForceImpulse::Params kParams{0.824, 2.493, 80.54, 50.0};

TEST(ForceImpulse, ModelIsProportionalOnImpulseAndDifferentialOnTorque) {
  const StateSpace m = ForceImpulse::model(kParams);
  ASSERT_EQ(m.states(), 0);
  const double b = kParams.beta;
  EXPECT_DOUBLE_EQ(m.D(0, 0), b * kParams.Kp);
  EXPECT_DOUBLE_EQ(m.D(0, 1), -b * kParams.Kp);
  EXPECT_DOUBLE_EQ(m.D(0, 2), -b * kParams.Kv);
  EXPECT_DOUBLE_EQ(m.D(0, 3), (1.0 - b) * kParams.Rg);
}

// Fig. 5.2 with the two-spring system: P_s / P^cmd is (5.1)-(5.3), and with the quadruple-root
// design (5.5)-(5.7) the external force impulse follows (5.8),
// P_e / P^cmd = omega_ae^4 / (s + omega_ae)^4.
TEST(ForceImpulse, ClosedLoopOnTwoSpringSystemIs5_1And5_8) {
  const PlantParams plant = load_profile("default").plant;
  const double ke = plant.Ke_Nm_rad;
  const ForceImpulse::Params p = design_force_impulse(plant, ke);
  Diagram d;
  d.input("P_cmd");
  d.block("fi", ForceImpulse::model(p), {"P_cmd", "P_s", "tau_s", "omega_l"}, {"omega_m"});
  d.block("plant", test::two_spring_model(plant, ke), {"omega_m"}, {"tau_s", "omega_l", "tau_ext"});
  d.block("P_s", Integrator::model({1.0}), {"tau_s"}, {"P_s"});
  d.block("P_e", Integrator::model({1.0}), {"tau_ext"}, {"P_e"});
  d.output("P_s").output("P_e");
  const StateSpace loop = d.linear_model();
  const double c = p.beta * plant.Ks_Nm_rad / plant.Rg;
  const double wae2 = ke / plant.Jl_kgm2;
  const double wre2 = (ke + p.beta * plant.Ks_Nm_rad) / plant.Jl_kgm2;
  const double wae = std::sqrt(wae2);
  for (const double w : {1.0, 60.0, 129.0, 300.0, 3000.0}) {
    const std::complex<double> s(0.0, w);
    const auto num = (s * s + wae2) * c * p.Kp;  // (5.2)
    const auto den = std::pow(s, 4) + c * p.Kv * std::pow(s, 3) + (wre2 + c * p.Kp) * s * s +
                     c * p.Kv * wae2 * s + c * p.Kp * wae2;     // (5.3)
    const auto g_pe = std::pow(wae, 4) / std::pow(s + wae, 4);  // (5.8)
    const auto h = loop.frequency_response(w);
    EXPECT_LT(std::abs(h(0, 0) - num / den), 1e-9 * std::abs(num / den)) << w;
    EXPECT_LT(std::abs(h(1, 0) - g_pe), 1e-6 * std::abs(g_pe)) << w;
  }
}

TEST(ForceImpulse, StepIsTheControlLaw) {
  ForceImpulse fi(kParams, kTs);
  const double b = kParams.beta;
  EXPECT_NEAR(fi.step(0.2, 0.05, 1.5, 0.3),
              b * (kParams.Kp * 0.15 - kParams.Kv * 1.5) + (1.0 - b) * kParams.Rg * 0.3, 1e-12);
}

TEST(ForceImpulse, StepDoesNotAllocate) {
  ForceImpulse fi(kParams, kTs);
  test::AllocationGuard guard;
  double sum = 0.0;
  for (int k = 0; k < 100; ++k) sum += fi.step(0.2, 0.001 * k, 0.1, 0.01);
  EXPECT_EQ(guard.allocations(), 0u);
  EXPECT_TRUE(std::isfinite(sum));
}

TEST(ForceImpulse, InvalidParamsNameTheField) {
  try {
    ForceImpulse bad({0.824, -1.0, 80.54, 50.0}, kTs);
    FAIL() << "expected an exception";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("force_impulse.Kv"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace jointrig
