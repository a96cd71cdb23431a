#include "rt_core/linear/plant_model.hpp"

#include <gtest/gtest.h>

#include <algorithm>

#include "rigs/profile/profile.hpp"
#include "rt_core/controllers/controller.hpp"
#include "rt_core/linear/closed_loop.hpp"
#include "tests/support/closed_loop_sim.hpp"

namespace jointrig {
namespace {

int out(std::string_view name) {
  return static_cast<int>(std::find(kPlantOutputs.begin(), kPlantOutputs.end(), name) -
                          kPlantOutputs.begin());
}

PlantParams params() {
  PlantParams p;
  p.Kt_Nm_A = 0.49;
  p.Jm_kgm2 = 1.44e-4;
  p.Dm_Nms_rad = 0.0;
  p.Jl_kgm2 = 0.1552;
  p.Ks_Nm_rad = 1.258e4;
  p.Rg = 50.0;
  p.Ke_Nm_rad = 2592.0;
  p.g_trq_rad_s = 6280.0;
  p.g_acc_rad_s = 6280.0;
  return p;
}

// The free two-inertia system has its anti-resonance omega_a in a_m / tau_m and its resonance
// omega_r in the poles (2.30)-(2.32 with alpha = 1).
TEST(PlantModel, FreeJointHasAntiResonanceAndResonance) {
  const PlantParams p = params();
  const StateSpace m = two_inertia_model(p, {});
  const Eigen::VectorXcd poles = m.poles();
  double max_imag = 0.0;
  for (const auto& z : poles) max_imag = std::max(max_imag, std::abs(z.imag()));
  EXPECT_NEAR(max_imag, p.omega_r(), 1e-6 * p.omega_r());
  const auto h = m.siso(out("a_m_rad_s2"), 0).frequency_response(p.omega_a())(0, 0);
  EXPECT_LT(std::abs(h),
            1e-6 * std::abs(m.siso(out("a_m_rad_s2"), 0).frequency_response(1.0)(0, 0)));
}

// Sign conventions of rt_core/core/types.hpp: positive current accelerates motor and load
// positively, winds the spring positively; a positive external torque decelerates the load.
TEST(PlantModel, SignConventions) {
  const StateSpace m = two_inertia_model(params(), {});
  EXPECT_GT(m.D(out("a_m_rad_s2"), 0), 0.0);
  EXPECT_LT(m.D(out("a_l_rad_s2"), 1), 0.0);
  EXPECT_DOUBLE_EQ(m.D(out("tau_ext_Nm"), 1), 1.0);
  // Static: with the environment, a constant current gives tau_s = K_t i_q R_g = tau_l^ext.
  PlantModelOptions o;
  o.Ke_Nm_rad = 2592.0;
  const StateSpace e = two_inertia_model(params(), o);
  const auto dc = e.evaluate({1e-9, 0.0});
  EXPECT_NEAR(dc(out("tau_s_Nm"), 0).real(), 0.49 * 50.0, 1e-6);
  EXPECT_NEAR(dc(out("tau_ext_Nm"), 0).real(), 0.49 * 50.0, 1e-6);
  EXPECT_GT(dc(out("theta_l_rad"), 0).real(), 0.0);
}

TEST(PlantModel, SensorLagsAddOneStateEach) {
  PlantModelOptions o;
  o.torque_sensor_lag = true;
  o.accelerometer_lag = true;
  o.current_bandwidth_rad_s = 6280.0;
  const StateSpace m = two_inertia_model(params(), o);
  EXPECT_EQ(m.states(), 7);
  const auto h = m.frequency_response(6280.0);
  EXPECT_NEAR(std::abs(h(out("tau_s_Nm"), 1) / h(out("tau_s_true_Nm"), 1)), 1.0 / std::sqrt(2.0),
              1e-9);
}

// The stepped Controller and the discrete linear model of the closed loop agree exactly: the
// diagram that the tick runs is the diagram that the analysis interconnects.
TEST(ClosedLoop, SteppedControllerMatchesDiscreteLinearModel) {
  const PlantParams p = params();
  const double ts = 125e-6;
  Controller c = make_controller({"dob", {}, {}}, p, ts);
  const StateSpace plant = two_inertia_model(p, {});
  const auto ref = [](double t) { return t > 0.001 ? 100.0 : 0.0; };
  const auto te = [](double t) { return t > 0.01 ? 1.0 : 0.0; };
  const auto trace = test::simulate_loop(c, plant, ref, te, 400);
  const StateSpace loop =
      close_loop(c.diagram(), plant, {"plant.omega_m_rad_s", "plant.tau_s_Nm"}).linear_model(ts);
  Eigen::VectorXd x = Eigen::VectorXd::Zero(loop.states());
  const auto w = trace.channel("omega_m_rad_s");
  const auto tau = trace.channel("tau_s_Nm");
  for (int k = 0; k < 400; ++k) {
    const Eigen::Vector2d u(ref(k * ts), te(k * ts));
    const Eigen::VectorXd y = loop.C * x + loop.D * u;
    x = loop.A * x + loop.B * u;
    EXPECT_NEAR(w[k], y(0), 1e-9 * (1.0 + std::abs(y(0)))) << k;
    EXPECT_NEAR(tau[k], y(1), 1e-9 * (1.0 + std::abs(y(1)))) << k;
  }
}

}  // namespace
}  // namespace jointrig
