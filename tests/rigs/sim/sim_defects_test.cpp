// The seeded defects of the simulated rig (SimConfig::Defects): each changes the plant as its
// documentation says, and without them the rig is bit for bit the one before they existed.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <cstring>
#include <numbers>
#include <string>

#include "rigs/profile/profile.hpp"
#include "rigs/sim/rng.hpp"
#include "rigs/sim/sim_rig.hpp"
#include "tests/support/alloc_counter.hpp"

namespace jointrig {
namespace {

constexpr double kTs = 125e-6;

SimConfig realistic() {
  return load_profile("default").sim;
}

// FNV-1a over the bytes of every measured sample and of the true state of `ticks` ticks of a
// deterministic staircase of current and disturbance torque.
std::uint64_t run_hash(const SimConfig& c, int ticks) {
  SimRig rig(c, kTs);
  rig.activate();
  Rng rng(7);
  std::uint64_t h = 1469598103934665603ull;
  auto mix = [&h](double v) {
    std::uint64_t bits = 0;
    std::memcpy(&bits, &v, sizeof bits);
    for (int b = 0; b < 8; ++b) {
      h ^= (bits >> (8 * b)) & 0xffu;
      h *= 1099511628211ull;
    }
  };
  Actuation a;
  for (int k = 0; k < ticks; ++k) {
    if (k % 200 == 0) {
      a.iq_ref_A = 4.0 * (2.0 * rng.uniform() - 1.0);
      a.tau_d_cmd_Nm = 5.0 * (2.0 * rng.uniform() - 1.0);
    }
    rig.write(a);
    Sensors s;
    rig.read(s);
    for (const double v : {s.theta_m_rad, s.omega_m_rad_s, s.iq_A, s.tau_s_Nm, s.a_l_rad_s2,
                           s.theta_l_rad, s.omega_l_rad_s, s.tau_d_Nm}) {
      mix(v);
    }
    const auto& t = rig.truth();
    for (const double v :
         {t.theta_m_rad, t.omega_m_rad_s, t.theta_l_rad, t.omega_l_rad_s, t.tau_s_Nm, t.tau_e_Nm}) {
      mix(v);
    }
  }
  return h;
}

// The hashes of the rig as it was before the defects were added (commit ae4c6b4, the same
// run): the default profile's rig with each integrator, in contact with its unilateral wall.
TEST(SimDefects, WithoutDefectsTheRigIsBitForBitTheSame) {
  SimConfig c = realistic();
  EXPECT_FALSE(c.defects.any());
  EXPECT_EQ(run_hash(c, 8000), 0xc0ee76f6ed9f7e11ull) << std::hex << run_hash(c, 8000);
  c.integrator = SimIntegrator::rk4;
  EXPECT_EQ(run_hash(c, 8000), 0xe904a3e9086927e5ull) << std::hex << run_hash(c, 8000);
}

// A free joint driven by a constant current settles at K_t i = D_m w + F_c (the load needs no
// torque at constant speed): both friction terms scale.
double terminal_motor_velocity(const SimConfig& c, double iq_A) {
  SimRig rig(c, kTs);
  rig.activate();
  for (int k = 0; k < 24000; ++k) rig.write({iq_A, 0.0});
  return rig.truth().omega_m_rad_s;
}

SimConfig free_joint() {
  SimConfig c = realistic();
  c.environment.mode = EnvironmentMode::none;
  return c;
}

TEST(SimDefects, FrictionScaleScalesViscousAndCoulombFriction) {
  SimConfig c = free_joint();
  const double iq = 0.1;
  const double kt = c.plant.Kt_Nm_A;
  const double w0 = terminal_motor_velocity(c, iq);
  EXPECT_NEAR(w0, (kt * iq - c.coulomb_Nm) / c.plant.Dm_Nms_rad, 1e-3 * w0);
  c.defects.friction_scale = 1.5;
  const double w1 = terminal_motor_velocity(c, iq);
  EXPECT_NEAR(w1, (kt * iq - 1.5 * c.coulomb_Nm) / (1.5 * c.plant.Dm_Nms_rad), 1e-3 * w1);
  const SimRig rig(c, kTs);
  EXPECT_DOUBLE_EQ(rig.config().plant.Dm_Nms_rad, 1.5 * realistic().plant.Dm_Nms_rad);
  EXPECT_DOUBLE_EQ(rig.config().coulomb_Nm, 1.5 * realistic().coulomb_Nm);
  EXPECT_EQ(rig.config().defects.friction_scale, 1.0);  // folded into the plant that runs
}

// The load held by a stiff bilateral spring: at rest the motor's torque is all in the gear,
// tau_s = R_g K_t i, and the twist is tau_s / K_s.
struct Held {
  double twist_rad;
  double tau_s_Nm;
  double measured_tau_s_Nm;
};
Held held_load(SimConfig c, double iq_A, int ticks = 40000) {
  c.environment.mode = EnvironmentMode::bilateral;
  c.environment.Ke_Nm_rad = 5e4;
  c.environment.De_Nms_rad = 50.0;
  c.sensors.torque_noise_Nm = 0.0;
  SimRig rig(c, kTs);
  rig.activate();
  Sensors s;
  for (int k = 0; k < ticks; ++k) {
    rig.write({iq_A, 0.0});
    rig.read(s);
  }
  const auto& t = rig.truth();
  return {t.theta_m_rad / c.plant.Rg - t.theta_l_rad, t.tau_s_Nm, s.tau_s_Nm};
}

TEST(SimDefects, StiffnessScaleScalesTheSpring) {
  SimConfig c = realistic();
  const Held nominal = held_load(c, 0.5);
  c.defects.stiffness_scale = 0.8;
  const Held soft = held_load(c, 0.5);
  EXPECT_NEAR(nominal.tau_s_Nm, soft.tau_s_Nm, 1e-3 * nominal.tau_s_Nm);
  EXPECT_NEAR(nominal.tau_s_Nm / nominal.twist_rad, c.plant.Ks_Nm_rad, 1e-4 * c.plant.Ks_Nm_rad);
  EXPECT_NEAR(soft.tau_s_Nm / soft.twist_rad, 0.8 * c.plant.Ks_Nm_rad, 1e-4 * c.plant.Ks_Nm_rad);
}

TEST(SimDefects, KtErrorScalesTheMotorTorque) {
  SimConfig c = realistic();
  const double iq = 0.5;
  const double rg_kt_i = c.plant.Rg * c.plant.Kt_Nm_A * iq;
  // Within the Coulomb friction's share (R_g F_c = 0.5 N m at most; at rest it is regularised).
  EXPECT_NEAR(held_load(c, iq).tau_s_Nm, rg_kt_i, 0.02 * rg_kt_i);
  c.defects.kt_error = -0.1;
  EXPECT_NEAR(held_load(c, iq).tau_s_Nm, 0.9 * rg_kt_i, 0.02 * rg_kt_i);
  EXPECT_NEAR(held_load(c, iq).tau_s_Nm / held_load(realistic(), iq).tau_s_Nm, 0.9, 1e-3);
}

TEST(SimDefects, SensorOffsetShowsAtRestAndGainErrorScalesTheReading) {
  SimConfig c = realistic();
  c.environment.mode = EnvironmentMode::none;
  c.defects.torque_offset_Nm = 0.5;
  SimRig rig(c, kTs);
  rig.activate();
  double sum = 0.0;
  const int n = 8000;
  for (int k = 0; k < n; ++k) {
    rig.write({});
    Sensors s;
    rig.read(s);
    sum += s.tau_s_Nm;
    EXPECT_EQ(rig.truth().tau_s_Nm, 0.0);
  }
  EXPECT_NEAR(sum / n, 0.5, 1e-3);  // noise 0.01 N m: the mean's sigma is 1e-4

  SimConfig g = realistic();
  g.defects.torque_gain_error = 0.05;
  const Held h = held_load(g, 0.5);
  EXPECT_NEAR(h.measured_tau_s_Nm, 1.05 * h.tau_s_Nm, 1e-6 * h.tau_s_Nm);
}

// Inside the dead zone the gear transmits nothing; outside, the spring is shifted by b/2.
class SimBacklash : public ::testing::TestWithParam<SimIntegrator> {};

TEST_P(SimBacklash, NoSpringTorqueInsideTheDeadZone) {
  SimConfig c = realistic();
  c.integrator = GetParam();
  c.coulomb_Nm = 0.0;
  c.environment.mode = EnvironmentMode::bilateral;
  c.environment.Ke_Nm_rad = 5e4;
  c.environment.De_Nms_rad = 50.0;
  const double b = 0.2 * std::numbers::pi / 180.0;  // 0.2 degrees
  c.defects.backlash_rad = b;
  SimRig rig(c, kTs);
  rig.activate();
  const double iq = 0.2;
  int inside = 0;
  int outside = 0;
  for (int k = 0; k < 40000; ++k) {
    rig.write({iq, 0.0});
    const auto& t = rig.truth();
    const double twist = t.theta_m_rad / c.plant.Rg - t.theta_l_rad;
    const double rate = t.omega_m_rad_s / c.plant.Rg - t.omega_l_rad_s;
    if (std::abs(twist) <= 0.5 * b) {
      ++inside;
      ASSERT_EQ(t.tau_s_Nm, 0.0) << "tick " << k;
    } else {
      ++outside;
      const double expected =
          c.plant.Ks_Nm_rad * (twist - std::copysign(0.5 * b, twist)) + c.Ds_Nms_rad * rate;
      ASSERT_NEAR(t.tau_s_Nm, expected, 1e-9) << "tick " << k;
    }
  }
  EXPECT_GT(inside, 10);  // the motor crossed the gap first
  EXPECT_GT(outside, 1000);
  // At rest the twist is the lost motion's half plus the elastic twist R_g K_t i / K_s.
  const auto& t = rig.truth();
  const double tau = c.plant.Rg * c.plant.Kt_Nm_A * iq;
  EXPECT_NEAR(t.tau_s_Nm, tau, 1e-3 * tau);
  EXPECT_NEAR(t.theta_m_rad / c.plant.Rg - t.theta_l_rad, 0.5 * b + tau / c.plant.Ks_Nm_rad,
              1e-3 * b);
}

INSTANTIATE_TEST_SUITE_P(Integrators, SimBacklash,
                         ::testing::Values(SimIntegrator::exponential, SimIntegrator::rk4));

TEST(SimDefects, ReadAndWriteWithEveryDefectDoNotAllocate) {
  SimConfig c = realistic();
  c.defects = {1.5, 0.8, 0.0035, 0.5, 0.02, -0.1};
  SimRig rig(c, kTs);
  rig.activate();
  Sensors s;
  test::AllocationGuard guard;
  for (int k = 0; k < 1000; ++k) {
    rig.write({0.5, 1.0});
    rig.read(s);
  }
  EXPECT_EQ(guard.allocations(), 0u);
}

TEST(SimDefects, BadValuesNameTheField) {
  auto error = [](const std::string& key, double v) {
    SimConfig c = realistic();
    try {
      set_sim_number(c, key, v, "rig.");
      c.validate();
    } catch (const std::invalid_argument& e) {
      return std::string(e.what());
    }
    return std::string("accepted");
  };
  EXPECT_EQ(error("defects.stiffness_scale", 0.0), "rig.defects.stiffness_scale: must be positive");
  EXPECT_EQ(error("defects.friction_scale", -1.0),
            "rig.defects.friction_scale: must not be negative");
  EXPECT_EQ(error("defects.backlash_rad", -0.1), "rig.defects.backlash_rad: must not be negative");
  EXPECT_EQ(error("defects.kt_error", -1.0), "sim.defects.kt_error: must be above -1");
  EXPECT_EQ(error("defects.torque_gain_error", -2.0),
            "sim.defects.torque_gain_error: must be above -1");
  EXPECT_EQ(error("defects.torque_offset_Nm", 0.5), "accepted");
}

TEST(SimDefects, IdealClearsThem) {
  SimConfig c = realistic();
  c.defects.backlash_rad = 0.01;
  c.defects.torque_offset_Nm = 1.0;
  c.ideal = true;
  EXPECT_FALSE(c.effective().defects.any());
}

}  // namespace
}  // namespace jointrig
