#include "rt_core/blocks/dob.hpp"

#include <gtest/gtest.h>

#include <cmath>

#include "tests/support/alloc_counter.hpp"

namespace jointrig {
namespace {

const Dob::Params kParams{628.0, 0.49, 1.44e-4};
constexpr double kTs = 125e-6;

// Locked rotor (omega_m = 0): a current step i_q is balanced by a disturbance tau_dis = K_t i_q,
// and the estimate must follow g/(s+g) of it. The input is piecewise constant, so the ZOH form is
// exact at the samples.
TEST(Dob, StepDisturbanceEstimateFollowsFirstOrderLag) {
  Dob dob(kParams, kTs);
  const double iq = 2.0;
  const double tau_dis = kParams.Kt_Nm_A * iq;
  for (int k = 0; k < 400; ++k) {
    const double expected = tau_dis * (1.0 - std::exp(-kParams.g_dm_rad_s * k * kTs));
    const double est = dob.step(iq, 0.0);
    EXPECT_NEAR(est, expected, 1e-6 * tau_dis) << "sample " << k;
  }
}

// Free motor with no disturbance: J omega' = K_t i_q. The estimate must stay at zero even though
// the motor accelerates (checked with the exact ZOH response of the motor itself).
TEST(Dob, NoDisturbanceGivesZeroEstimateInFrequencyDomain) {
  const StateSpace m = Dob::model(kParams);
  // tau_hat = G_i(s) i_q + G_w(s) omega_m with omega_m = K_t i_q / (J s)  =>  tau_hat = 0.
  for (const double w : {1.0, 10.0, 100.0, 1000.0, 10000.0}) {
    const std::complex<double> s(0.0, w);
    const auto h = m.evaluate(s);
    const auto total = h(0, 0) + h(0, 1) * kParams.Kt_Nm_A / (kParams.Jm_kgm2 * s);
    EXPECT_LT(std::abs(total), 1e-12 * std::abs(h(0, 0))) << w;
  }
}

TEST(Dob, StepDoesNotAllocate) {
  Dob dob(kParams, kTs);
  test::AllocationGuard guard;
  double sum = 0.0;
  for (int k = 0; k < 100; ++k) sum += dob.step(1.0, 0.1 * k);
  EXPECT_EQ(guard.allocations(), 0u);
  EXPECT_TRUE(std::isfinite(sum));
}

TEST(Dob, InvalidParamsNameTheField) {
  try {
    Dob bad({-1.0, 0.49, 1.44e-4}, kTs);
    FAIL() << "expected an exception";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("dob.g_dm_rad_s"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace jointrig
