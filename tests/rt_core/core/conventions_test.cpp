// The sign conventions of rt_core/core/types.hpp, each held by an assertion on the simulated rig
// (rigs/sim/sim_rig.hpp, ideal linear configuration) and on the linear plant model
// (rt_core/linear/plant_model.hpp), and the sign of one controller's tau_l^ext estimate (ltc_dob's
// LTOB).

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <string_view>

#include "rigs/profile/profile.hpp"
#include "rigs/sim/sim_rig.hpp"
#include "rt_core/controllers/controller.hpp"
#include "rt_core/linear/closed_loop.hpp"
#include "rt_core/linear/plant_model.hpp"

namespace jointrig {
namespace {

constexpr double kTs = 125e-6;

// The default profile's rig, linear (the ideal rig's actuators and sensors: SimConfig::effective)
// but with the profile's torsion damping D_s, and whatever environment damping a test sets (the
// ideal rig has neither, as the analysis): the conventions hold with damping too, and a test
// against a wall needs it to come to rest. Free load (no environment) unless asked, and no
// disturbance rotor (J_L = J_l), so that the nominal parameters are the true ones.
SimConfig ideal_rig(EnvironmentMode mode = EnvironmentMode::none) {
  const SimConfig profile = load_profile("default").sim;
  SimConfig c = profile;
  c.ideal = true;
  c.environment.mode = mode;
  c = c.effective();
  c.ideal = false;
  c.Ds_Nms_rad = profile.Ds_Nms_rad;
  c.environment.theta_c_rad = 0.0;
  c.disturbance.rotor_inertia_kgm2 = 0.0;
  return c;
}

int out(std::string_view name) {
  return static_cast<int>(std::find(kPlantOutputs.begin(), kPlantOutputs.end(), name) -
                          kPlantOutputs.begin());
}

// "K_t iq > 0 accelerates the motor positively" and "the load moves in the same direction as the
// motor through the gear": from rest, a positive current turns motor and load positively, and
// tau_s = K_s (theta_m / R_g - theta_l) + D_s (omega_m / R_g - omega_l) holds throughout.
TEST(Conventions, PositiveCurrentTurnsMotorAndLoadPositively) {
  const SimConfig c = ideal_rig();
  SimRig rig(c, kTs);
  rig.activate();
  Sensors s;
  for (int k = 0; k < 800; ++k) {  // 0.1 s
    rig.write({0.5, 0.0});
    rig.read(s);
    const SimRig::Truth& t = rig.truth();
    if (k == 0) {
      EXPECT_GT(s.omega_m_rad_s, 0.0);  // the motor moves first ...
      EXPECT_GT(s.theta_m_rad, 0.0);
    }
    const double torsion = c.plant.Ks_Nm_rad * (t.theta_m_rad / c.plant.Rg - t.theta_l_rad) +
                           c.Ds_Nms_rad * (t.omega_m_rad_s / c.plant.Rg - t.omega_l_rad_s);
    EXPECT_NEAR(t.tau_s_Nm, torsion, 1e-9 * (1e-3 + std::abs(t.tau_s_Nm)));
  }
  EXPECT_GT(s.theta_l_rad, 0.0);  // ... and drags the load along, positively
  EXPECT_GT(s.omega_l_rad_s, 0.0);
  EXPECT_GT(s.theta_m_rad, 0.9 * c.plant.Rg * s.theta_l_rad);  // through R_g, not 1:1
  EXPECT_LT(s.theta_m_rad, 1.1 * c.plant.Rg * s.theta_l_rad);

  // The linear model: the current's feedthrough to a_m is +K_t / J_m (ideal current loop).
  const StateSpace m = two_inertia_model(c.plant, {});
  EXPECT_NEAR(m.D(out("a_m_rad_s2"), 0), c.plant.Kt_Nm_A / c.plant.Jm_kgm2, 1e-9);
}

// "tau_s > 0 accelerates the load positively": on a free load J_l a_l = tau_s, sample by sample.
TEST(Conventions, PositiveTorsionTorqueAcceleratesTheLoad) {
  const SimConfig c = ideal_rig();
  SimRig rig(c, kTs);
  rig.activate();
  Sensors s;
  int positive = 0;
  for (int k = 0; k < 800; ++k) {
    rig.write({k < 400 ? 0.5 : -0.5, 0.0});
    rig.read(s);
    EXPECT_NEAR(c.plant.Jl_kgm2 * s.a_l_rad_s2, s.tau_s_Nm, 1e-9 * (1.0 + std::abs(s.tau_s_Nm)));
    positive += s.tau_s_Nm > 0.0 ? 1 : 0;
  }
  EXPECT_GT(positive, 100);  // both signs were exercised
  EXPECT_LT(positive, 700);
}

// A positive motor current against a wall twists the joint positively: tau_s > 0, and at rest
// the motor's K_t iq balances tau_s / R_g (2.9), the wall's torque tau_e = tau_s pushing back.
TEST(Conventions, PositiveCurrentAgainstAWallGivesPositiveTorsion) {
  SimConfig c = ideal_rig(EnvironmentMode::bilateral);
  c.environment.Ke_Nm_rad = 2000.0;
  c.environment.De_Nms_rad = 20.0;  // damped, so that the joint comes to rest
  SimRig rig(c, kTs);
  rig.activate();
  const double iq = 0.5;
  Sensors s;
  for (int k = 0; k < 40000; ++k) {  // 5 s
    rig.write({iq, 0.0});
    rig.read(s);
  }
  const SimRig::Truth& t = rig.truth();
  EXPECT_NEAR(std::abs(s.omega_l_rad_s), 0.0, 1e-6);
  EXPECT_NEAR(s.tau_s_Nm, c.plant.Kt_Nm_A * iq * c.plant.Rg, 1e-3 * c.plant.Kt_Nm_A * c.plant.Rg);
  EXPECT_GT(t.tau_s_Nm, 0.0);
  EXPECT_NEAR(t.tau_e_Nm, t.tau_s_Nm, 1e-6);  // tau_l^ext against positive motion
  EXPECT_NEAR(t.tau_e_Nm, c.environment.Ke_Nm_rad * t.theta_l_rad, 1e-9);  // K_e (theta_l - 0)
  EXPECT_GT(t.theta_l_rad, 0.0);
}

// "tau_d > 0 accelerates the load in + direction; tau_l^ext = -tau_d": the rig pushed by
// tau_d = +1 N m moves exactly as the linear model whose external torque input is -1 N m, and
// the linear model's tau_l^ext enters J_l a_l = tau_s - tau_l^ext with a minus sign.
TEST(Conventions, DisturbanceTorqueIsMinusTheExternalTorque) {
  const SimConfig c = ideal_rig();
  SimRig rig(c, kTs);
  rig.activate();
  PlantModelOptions o;
  o.Ds_Nms_rad = c.Ds_Nms_rad;
  const StateSpace continuous = two_inertia_model(c.plant, o);
  const StateSpace m = discretize_zoh(continuous, kTs);
  EXPECT_NEAR(continuous.D(out("a_l_true_rad_s2"), 1), -1.0 / c.plant.Jl_kgm2, 1e-12);
  EXPECT_NEAR(continuous.D(out("tau_ext_Nm"), 1), 1.0, 1e-12);
  Eigen::VectorXd x = Eigen::VectorXd::Zero(m.states());
  Sensors s;
  for (int k = 0; k < 800; ++k) {
    rig.write({0.0, 1.0});
    x = m.A * x + m.B * Eigen::Vector2d(0.0, -1.0);
    rig.read(s);
    const Eigen::VectorXd y = m.C * x + m.D.col(1) * -1.0;
    EXPECT_NEAR(s.theta_l_rad, y(out("theta_l_rad")), 1e-9 * (1.0 + std::abs(s.theta_l_rad)));
    EXPECT_NEAR(s.tau_s_Nm, y(out("tau_s_Nm")), 1e-9 * (1.0 + std::abs(s.tau_s_Nm)));
    EXPECT_DOUBLE_EQ(s.tau_d_Nm, 1.0);  // measured in the load's positive direction
    if (k == 0) {
      EXPECT_GT(s.a_l_rad_s2, 0.0);
    }
  }
  EXPECT_GT(s.theta_l_rad, 0.0);
}

// The LTOB of ltc_dob estimates tau_l^ext = -tau_d: pushing the load with tau_d = -2 N m (an
// environment holding it back by +2 N m), the estimate settles at +2 N m, and the controller,
// asked for tau_l^cmd = 0, lets the load go the way it is pushed (negative).
TEST(Conventions, LtobEstimateHasTheSignOfTauLExt) {
  const SimConfig c = ideal_rig();
  SimRig rig(c, kTs);
  rig.activate();
  Controller ctrl = make_controller({"ltc_dob", {}, {}}, c.plant, kTs);
  const int est = ctrl.signal_index("tau_ext_hat_Nm");
  ASSERT_GE(est, 0);
  const double tau_d = -2.0;
  Sensors s;
  rig.read(s);
  for (int k = 0; k < 800; ++k) {  // 0.1 s: (g_dl = 350 rad/s)^3 low pass settled
    const double iq = ctrl.step(s, 0.0);
    rig.write({iq, tau_d});
    rig.read(s);
  }
  EXPECT_NEAR(ctrl.signal(est), -tau_d, 0.01 * std::abs(tau_d));
  EXPECT_LT(s.omega_l_rad_s, 0.0);
}

// Hence G_bf = a_l / tau_l^ext is negative at low frequency: about -1/J_ln for ltc_dob (the load
// behaves as its own inertia; (2.26) at 1 rad/s is 1.1 % below that by the finite g_dm), closed
// around the linear model with a free load.
TEST(Conventions, BackForwardDrivabilityIsNegativeAtLowFrequency) {
  const PlantParams p = load_profile("default").plant;
  const Controller c = make_controller({"ltc_dob", {}, {}}, p, kTs);
  const StateSpace m =
      close_loop(c.diagram(), two_inertia_model(p, {}), {"plant.a_l_true_rad_s2"}).linear_model();
  const auto g_bf = m.frequency_response(1.0)(0, 1);  // input 1: tau_ext_in_Nm = tau_l^ext
  EXPECT_LT(g_bf.real(), 0.0);
  EXPECT_NEAR(g_bf.real(), -1.0 / p.Jl_kgm2, 0.02 / p.Jl_kgm2);
  EXPECT_NEAR(g_bf.imag(), 0.0, 1e-2 / p.Jl_kgm2);
}

}  // namespace
}  // namespace jointrig
