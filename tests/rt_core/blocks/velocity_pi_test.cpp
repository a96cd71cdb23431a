#include "rt_core/blocks/velocity_pi.hpp"

#include <gtest/gtest.h>

#include <cmath>

#include "rigs/profile/profile.hpp"
#include "rt_core/design/design_errc.hpp"
#include "rt_core/linear/diagram.hpp"
#include "tests/support/alloc_counter.hpp"

namespace jointrig {
namespace {

constexpr double kTs = 125e-6;

TEST(VelocityPi, ModelIsPiOnTheVelocityError) {
  const VelocityPi::Params p{0.5, 300.0};
  const StateSpace m = VelocityPi::model(p);
  for (const double w : {1.0, 100.0, 10000.0}) {
    const std::complex<double> s(0.0, w);
    const auto pi = p.Kps_A_s_rad + p.Kis_A_rad / s;  // (4.1): (K_ps s + K_is) / s
    EXPECT_LT(std::abs(m.frequency_response(w)(0, 0) - pi), 1e-9 * std::abs(pi));
    EXPECT_LT(std::abs(m.frequency_response(w)(0, 1) + pi), 1e-9 * std::abs(pi));
  }
}

// (4.1)-(4.3): with the gains of (4.2)-(4.3) and the motor J_m omega_m' = K_t i_q - D_m omega_m
// (nominal = true), the closed loop has the poles of s^2 + 2 zeta omega_n s + omega_n^2.
TEST(VelocityPi, DesignedLoopHasPolesOf4_1) {
  const PlantParams plant = load_profile("default").plant;
  for (const double zeta : {0.5, 0.7, 2.0}) {
    const double wn = 1000.0;
    const VelocityPi::Params p = design_velocity_pi(plant, wn, zeta);
    EXPECT_NEAR(p.Kis_A_rad, plant.Jm_kgm2 * wn * wn / plant.Kt_Nm_A, 1e-12);  // (4.3)
    Diagram d;
    d.input("omega_ref");
    d.block("pi", VelocityPi::model(p), {"omega_ref", "omega_m"}, {"iq"});
    d.block("motor",
            {Eigen::MatrixXd::Constant(1, 1, -plant.Dm_Nms_rad / plant.Jm_kgm2),
             Eigen::MatrixXd::Constant(1, 1, plant.Kt_Nm_A / plant.Jm_kgm2),
             Eigen::MatrixXd::Ones(1, 1), Eigen::MatrixXd::Zero(1, 1)},
            {"iq"}, {"omega_m"});
    d.output("omega_m");
    const StateSpace loop = d.linear_model();
    for (const auto& z : loop.poles()) {
      // Roots of s^2 + 2 zeta wn s + wn^2 satisfy z^2 + 2 zeta wn z + wn^2 = 0.
      EXPECT_LT(std::abs(z * z + 2.0 * zeta * wn * z + wn * wn), 1e-6 * wn * wn) << zeta;
    }
    EXPECT_NEAR(std::abs(loop.evaluate({1e-9, 0.0})(0, 0)), 1.0, 1e-9);
  }
}

TEST(VelocityPi, StepDoesNotAllocate) {
  VelocityPi pi({0.5, 300.0}, kTs);
  test::AllocationGuard guard;
  double sum = 0.0;
  for (int k = 0; k < 100; ++k) sum += pi.step(1.0, 0.01 * k);
  EXPECT_EQ(guard.allocations(), 0u);
  EXPECT_TRUE(std::isfinite(sum));
}

TEST(VelocityPi, InvalidParamsNameTheField) {
  auto message = [](auto f) {
    try {
      f();
    } catch (const std::invalid_argument& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  EXPECT_NE(message([] {
              VelocityPi bad({0.5, -1.0}, kTs);
            }).find("velocity_pi.Kis_A_rad"),
            std::string::npos);
  const PlantParams plant = load_profile("default").plant;
  // 2 zeta omega_n J_mn must exceed D_mn, or (4.2) gives K_ps <= 0.
  EXPECT_NE(
      message([&] { (void)design_velocity_pi(plant, 1000.0, 0.001); }).find("velocity_pi.zeta"),
      std::string::npos);
  EXPECT_NE(
      message([&] { (void)design_velocity_pi(plant, 0.0, 1.0); }).find("velocity_pi.omega_n_rad_s"),
      std::string::npos);
}

}  // namespace
}  // namespace jointrig
