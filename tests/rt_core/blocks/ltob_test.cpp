#include "rt_core/blocks/ltob.hpp"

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
Ltob::Params params(const PlantParams& p) {
  return {350.0, p.Ks_Nm_rad, p.Jl_kgm2, p.Rg};
}

// The LTOB as a transfer function, from (2.23)-(2.25): the estimate is
// g^3/(s+g)^3 (tau_s + J_ln s^2 tau_s / K_sn - J_ln s omega_m / R_g).
TEST(Ltob, TransferFunctionIsBinomialLowPassOfReconstructedExternalTorque) {
  const PlantParams p = nominal();
  const Ltob::Params lp = params(p);
  const StateSpace m = Ltob::model(lp);
  const double g = lp.g_dl_rad_s;
  for (const double w : test::logspace(1.0, 1e5, 60)) {
    const cd s(0.0, w);
    const cd f = g * g * g / std::pow(s + g, 3);
    const auto h = m.evaluate(s);
    const cd g_wm = -p.Jl_kgm2 * s / p.Rg * f;
    const cd g_ts = (1.0 + p.Jl_kgm2 * s * s / p.Ks_Nm_rad) * f;
    EXPECT_LT(std::abs(h(0, 0) - g_wm), 1e-9 * std::abs(g_wm)) << w;
    EXPECT_LT(std::abs(h(0, 1) - g_ts), 1e-9 * std::abs(g_ts)) << w;
  }
  // Observer poles at -g_dl, three times: the characteristic polynomial of A_dl is (s + g)^3.
  const Eigen::MatrixXd& a = m.A;
  EXPECT_NEAR(-a.trace(), 3.0 * g, 1e-9 * g);
  EXPECT_NEAR(-a.determinant(), g * g * g, 1e-9 * g * g * g);
}

// On the joint (with motor friction and any current), the estimate of the external torque is
// tau_l^ext filtered by g^3/(s+g)^3 and does not see the motor current at all.
TEST(Ltob, OnTheJointEstimateIsThirdOrderLagOfExternalTorque) {
  const PlantParams p = nominal();
  const Ltob::Params lp = params(p);
  Diagram d = test::plant_diagram(two_inertia_model(p, {}));
  d.block("ltob", Ltob::model(lp), {"omega_m_rad_s", "tau_s_Nm"}, {"tau_ext_hat_Nm"});
  d.output("tau_ext_hat_Nm");
  const StateSpace cl = d.linear_model();
  const double g = lp.g_dl_rad_s;
  for (const double w : test::logspace(1.0, 1e4, 40)) {
    const cd s(0.0, w);
    const auto h = cl.evaluate(s);
    const cd expected = g * g * g / std::pow(s + g, 3);
    EXPECT_LT(std::abs(h(0, 1) - expected), 1e-9 * std::abs(expected)) << w;
    EXPECT_LT(std::abs(h(0, 0)), 1e-9 * p.Kt_Nm_A * p.Rg) << w;  // current: no estimate
  }

  // Step of 2 N m at t = 0: exact (ZOH) samples of the joint and the continuous observer
  // against 2 (1 - e^{-gt} (1 + gt + (gt)^2 / 2)). The free joint accelerates under the step, and
  // the rounding of the growing plant states accumulates in the estimate (~1e-8 N m at 50 ms).
  const StateSpace dz = discretize_zoh(cl, kTs);
  Eigen::VectorXd x = Eigen::VectorXd::Zero(dz.states());
  const Eigen::Vector2d u(0.0, 2.0);
  for (int k = 0; k < 400; ++k) {
    const double gt = g * k * kTs;
    const double expected = 2.0 * (1.0 - std::exp(-gt) * (1.0 + gt + 0.5 * gt * gt));
    EXPECT_NEAR((dz.C * x + dz.D * u)(0), expected, 5e-8 * 2.0) << k;
    x = dz.A * x + dz.B * u;
  }
}

// step() on piecewise-constant inputs is exact at the samples:
// tau_s = T (omega_m = 0) gives T [1 - e^{-gt}(1 + gt + (gt)^2/2) + J_ln g^3/K_sn e^{-gt}(t - g
// t^2/2)], omega_m = W (tau_s = 0) gives -J_ln g^3 W / R_g t^2/2 e^{-gt}.
TEST(Ltob, StepFollowsClosedFormForConstantInputs) {
  const PlantParams p = nominal();
  const Ltob::Params lp = params(p);
  const double g = lp.g_dl_rad_s;
  const double jk = p.Jl_kgm2 / p.Ks_Nm_rad;
  Ltob torque(lp, kTs);
  Ltob velocity(lp, kTs);
  const double T = 3.0;
  const double W = 10.0;
  for (int k = 0; k < 800; ++k) {
    const double t = k * kTs;
    const double e = std::exp(-g * t);
    const double gt = g * t;
    const double from_torque =
        T * (1.0 - e * (1.0 + gt + 0.5 * gt * gt) + jk * g * g * g * e * (t - 0.5 * g * t * t));
    const double from_velocity = -p.Jl_kgm2 * g * g * g * W / p.Rg * 0.5 * t * t * e;
    EXPECT_NEAR(torque.step(0.0, T), from_torque, 1e-9 * T) << k;
    EXPECT_NEAR(velocity.step(W, 0.0), from_velocity, 1e-9 * 2.0) << k;
  }
}

TEST(Ltob, StepDoesNotAllocate) {
  Ltob ltob(params(nominal()), kTs);
  test::AllocationGuard guard;
  double sum = 0.0;
  for (int k = 0; k < 100; ++k) sum += ltob.step(0.1 * k, 1.0);
  EXPECT_EQ(guard.allocations(), 0u);
  EXPECT_TRUE(std::isfinite(sum));
}

TEST(Ltob, InvalidParamsNameTheField) {
  const PlantParams p = nominal();
  auto message = [&](Ltob::Params bad) {
    try {
      Ltob ltob(bad, kTs);
    } catch (const std::invalid_argument& e) {
      return std::string(e.what());
    }
    return std::string("no exception");
  };
  EXPECT_NE(message({0.0, p.Ks_Nm_rad, p.Jl_kgm2, p.Rg}).find("ltob.g_dl_rad_s"),
            std::string::npos);
  EXPECT_NE(message({350.0, -1.0, p.Jl_kgm2, p.Rg}).find("ltob.Ks_Nm_rad"), std::string::npos);
  EXPECT_NE(message({350.0, p.Ks_Nm_rad, NAN, p.Rg}).find("ltob.Jl_kgm2"), std::string::npos);
  EXPECT_NE(message({350.0, p.Ks_Nm_rad, p.Jl_kgm2, 0.0}).find("ltob.Rg"), std::string::npos);
}

}  // namespace
}  // namespace jointrig
