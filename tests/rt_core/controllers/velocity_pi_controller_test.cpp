// velocity_pi (Fig. 4.8): PI velocity control with the FPIDO, closed around the joint.

#include <gtest/gtest.h>

#include <cmath>

#include "rigs/profile/profile.hpp"
#include "rt_core/controllers/controller.hpp"
#include "rt_core/linear/closed_loop.hpp"
#include "rt_core/linear/plant_model.hpp"

namespace jointrig {
namespace {

// With the FPIDO the reaction tau_s / R_g is cancelled through the sensor and the motor-side
// viscous friction is seen through the DOB high-pass, J_m s omega_m = K_t i - D_m s/(s+g) omega_m,
// so that for any load (here the joint against K_en)
//   omega_m / omega_m^ref = K_t (s + g)(K_ps s + K_is) /
//       (J_m s^2 (s + g + D_m / J_m) + K_t (s + g)(K_ps s + K_is)),
// which tends to (4.1) as g_dm grows.
TEST(VelocityPiControl, ClosedLoopIsDecoupledFromTheLoad) {
  const PlantParams p = load_profile("default").plant;
  const Controller c = make_controller({"velocity_pi", {}, {}}, p, 125e-6);
  PlantModelOptions o;
  o.Ke_Nm_rad = p.Ke_Nm_rad;
  const StateSpace loop =
      close_loop(c.diagram(), two_inertia_model(p, o), {"plant.omega_m_rad_s"}).linear_model();
  const double g = c.design().gain("g_dm_rad_s");
  const double kps = c.design().gain("Kps_A_s_rad");
  const double kis = c.design().gain("Kis_A_rad");
  for (const double w : {1.0, 100.0, 312.0, 1000.0, 10000.0}) {
    const std::complex<double> s(0.0, w);
    const auto num = p.Kt_Nm_A * (s + g) * (kps * s + kis);
    const auto expected = num / (p.Jm_kgm2 * s * s * (s + g + p.Dm_Nms_rad / p.Jm_kgm2) + num);
    const auto got = loop.frequency_response(w)(0, 0);
    EXPECT_LT(std::abs(got - expected), 1e-8 * std::abs(expected)) << w;
  }
  EXPECT_EQ(c.design().reference, "omega_m^ref [rad/s]");
  EXPECT_NE(c.diagram().find("sum:loop_feedback"), nullptr);
}

}  // namespace
}  // namespace jointrig
