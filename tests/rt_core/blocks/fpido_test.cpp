#include "rt_core/blocks/fpido.hpp"

#include <gtest/gtest.h>

#include <cmath>

#include "rt_core/blocks/low_pass.hpp"
#include "rt_core/linear/diagram.hpp"
#include "tests/support/alloc_counter.hpp"

namespace jointrig {
namespace {

const Fpido::Params kParams{628.0, 0.49, 1.44e-4, 50.0, 6280.0};
constexpr double kTs = 125e-6;

// Fig. 4.6 built from the block: motor J_m omega_m' = K_t i_q - tau_oth - tau_s / R_g, the torque
// sensor L_trq (or none), the FPIDO, and i_q = tau_dis_hat / K_t (compensation only). Output: the
// net torque on the motor, which is minus the residual disturbance of Fig. 4.7.
StateSpace fig_4_6(const Fpido::Params& p) {
  Eigen::MatrixXd a(1, 1), b(1, 3), c(2, 1), d(2, 3);
  a << 0.0;
  b << p.Kt_Nm_A / p.Jm_kgm2, -1.0 / p.Jm_kgm2, -1.0 / (p.Rg * p.Jm_kgm2);
  c << 1.0, 0.0;
  d << 0.0, 0.0, 0.0, p.Kt_Nm_A, -1.0, -1.0 / p.Rg;
  Diagram dg;
  dg.input("tau_oth").input("tau_s");
  dg.block("motor", {a, b, c, d}, {"iq", "tau_oth", "tau_s"}, {"omega_m", "net_torque"});
  std::string measured = "tau_s";
  if (p.g_trq_rad_s > 0.0) {
    dg.block("sensor", LowPass::model({p.g_trq_rad_s}), {"tau_s"}, {"tau_s_meas"});
    measured = "tau_s_meas";
  }
  dg.block("fpido", Fpido::model(p), {"iq", "omega_m", measured}, {"tau_hat"});
  dg.gain("iq", 1.0 / p.Kt_Nm_A, "tau_hat");
  dg.gain("residual", -1.0, "net_torque");
  dg.output("residual");
  return dg.linear_model();
}

// Fig. 4.7: residual = s/(s+g_dm) (tau_oth + (1 - L_trq) tau_s / R_g); with an ideal sensor the
// torsion torque leaves nothing on the motor side.
TEST(Fpido, ResidualDisturbanceIsFig4_7) {
  for (const double g_trq : {6280.0, 0.0}) {
    Fpido::Params p = kParams;
    p.g_trq_rad_s = g_trq;
    const StateSpace loop = fig_4_6(p);
    const StateSpace equivalent = Fpido::residual_model(p);
    for (const double w : {1.0, 30.0, 628.0, 3000.0, 6280.0, 50000.0}) {
      const std::complex<double> s(0.0, w);
      const auto hp = s / (s + p.g_dm_rad_s);
      const auto l_trq = g_trq > 0.0 ? g_trq / (s + g_trq) : std::complex<double>(1.0);
      const std::complex<double> expected[2] = {hp, hp * (1.0 - l_trq) / p.Rg};
      for (int in = 0; in < 2; ++in) {
        const auto got_loop = loop.frequency_response(w)(0, in);
        const auto got_eq = equivalent.frequency_response(w)(0, in);
        EXPECT_LT(std::abs(got_loop - expected[in]), 1e-9 * (1.0 + std::abs(expected[in])))
            << "g_trq " << g_trq << " w " << w << " in " << in;
        EXPECT_LT(std::abs(got_eq - expected[in]), 1e-9 * (1.0 + std::abs(expected[in])))
            << "g_trq " << g_trq << " w " << w << " in " << in;
      }
    }
  }
}

// Motor at rest, no current, torsion torque step T: the measured reaction is compensated at once
// (T / R_g), and the DOB part, which sees a motor that does not accelerate, removes it at g_dm:
// tau_hat = T / R_g exp(-g_dm t), exact at the samples for piecewise-constant inputs.
TEST(Fpido, TorqueStepIsCompensatedThroughTheSensorThenDecays) {
  Fpido f(kParams, kTs);
  const double torque = 10.0;
  for (int k = 0; k < 200; ++k) {
    const double expected = torque / kParams.Rg * std::exp(-kParams.g_dm_rad_s * k * kTs);
    EXPECT_NEAR(f.step(0.0, 0.0, torque), expected, 1e-9) << k;
  }
}

TEST(Fpido, StepDoesNotAllocate) {
  Fpido f(kParams, kTs);
  test::AllocationGuard guard;
  double sum = 0.0;
  for (int k = 0; k < 100; ++k) sum += f.step(0.1, 0.01 * k, 1.0);
  EXPECT_EQ(guard.allocations(), 0u);
  EXPECT_TRUE(std::isfinite(sum));
}

TEST(Fpido, InvalidParamsNameTheField) {
  Fpido::Params p = kParams;
  p.Rg = 0.0;
  EXPECT_THROW(
      {
        try {
          Fpido bad(p, kTs);
        } catch (const std::invalid_argument& e) {
          EXPECT_NE(std::string(e.what()).find("fpido.Rg"), std::string::npos) << e.what();
          throw;
        }
      },
      std::invalid_argument);
  p = kParams;
  p.g_trq_rad_s = -1.0;
  EXPECT_THROW((void)Fpido::residual_model(p), std::invalid_argument);
}

}  // namespace
}  // namespace jointrig
