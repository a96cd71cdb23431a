#include "rigs/sim/sim_rig.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <iterator>
#include <numbers>
#include <string>
#include <vector>

#include "rigs/profile/profile.hpp"
#include "rigs/sim/rng.hpp"
#include "rt_core/linear/plant_model.hpp"
#include "tests/support/alloc_counter.hpp"

namespace jointrig {
namespace {

constexpr double kTs = 125e-6;

SimConfig realistic() {
  return load_profile("default").sim;
}

SimConfig ideal_bilateral() {
  SimConfig c = realistic();
  c.ideal = true;
  c.environment.mode = EnvironmentMode::bilateral;
  c.environment.theta_c_rad = 0.0;
  return c;
}

// A deterministic, piecewise-constant excitation (new level every `hold` ticks).
std::vector<double> staircase(int n, int hold, double amplitude, std::uint64_t seed) {
  Rng rng(seed);
  std::vector<double> v(static_cast<std::size_t>(n));
  double level = 0.0;
  for (int k = 0; k < n; ++k) {
    if (k % hold == 0) level = amplitude * (2.0 * rng.uniform() - 1.0);
    v[static_cast<std::size_t>(k)] = level;
  }
  return v;
}

int out(std::string_view name) {
  return static_cast<int>(std::find(kPlantOutputs.begin(), kPlantOutputs.end(), name) -
                          kPlantOutputs.begin());
}

// The honesty check: in the ideal linear configuration the nonlinear simulator is the linear
// two-inertia model of the analysis discretised exactly by ZOH, with either integrator.
class SimRigIdeal : public ::testing::TestWithParam<SimIntegrator> {};

TEST_P(SimRigIdeal, MatchesTheZohLinearModel) {
  SimConfig c = ideal_bilateral();
  c.integrator = GetParam();
  SimRig rig(c, kTs);
  rig.activate();

  // The ideal rig is the analysis' nominal plant: no D_s, no D_e, and (default profile) the
  // nominal [plant] with J_l + J_d as its one load inertia.
  const SimConfig e = c.effective();
  EXPECT_EQ(e.Ds_Nms_rad, 0.0);
  EXPECT_EQ(e.environment.De_Nms_rad, 0.0);
  const PlantParams nominal = load_profile("default").plant;
  EXPECT_DOUBLE_EQ(e.load_inertia_kgm2(), nominal.Jl_kgm2);
  EXPECT_EQ(e.plant.Kt_Nm_A, nominal.Kt_Nm_A);
  EXPECT_EQ(e.plant.Jm_kgm2, nominal.Jm_kgm2);
  EXPECT_EQ(e.plant.Dm_Nms_rad, nominal.Dm_Nms_rad);
  EXPECT_EQ(e.plant.Ks_Nm_rad, nominal.Ks_Nm_rad);
  EXPECT_EQ(e.plant.Rg, nominal.Rg);
  PlantParams p = c.plant;
  p.Jl_kgm2 = c.load_inertia_kgm2();
  PlantModelOptions o;
  o.Ke_Nm_rad = c.environment.Ke_Nm_rad;  // D_s = D_e = 0: the nominal model
  const StateSpace m = discretize_zoh(two_inertia_model(p, o), kTs);
  ASSERT_EQ(m.states(), 4);

  const int n = 8000;
  const auto iq = staircase(n, 40, 3.0, 7);
  const auto td = staircase(n, 64, 2.0, 8);
  Eigen::VectorXd x = Eigen::VectorXd::Zero(4);
  Eigen::Vector2d u_prev(0.0, 0.0);
  const char* names[] = {"theta_m_rad",   "omega_m_rad_s", "theta_l_rad",
                         "omega_l_rad_s", "tau_s_Nm",      "a_l_rad_s2"};
  double max_abs[6] = {};
  double max_err[6] = {};
  for (int k = 0; k < n; ++k) {
    Sensors s;
    ASSERT_EQ(rig.read(s), RigStatus::ok);
    // The rig samples at the end of the previous period: the held input is the previous one.
    const Eigen::VectorXd y = m.C * x + m.D * u_prev;
    const double sim[] = {s.theta_m_rad,   s.omega_m_rad_s, s.theta_l_rad,
                          s.omega_l_rad_s, s.tau_s_Nm,      s.a_l_rad_s2};
    for (int i = 0; i < 6; ++i) {
      const double lin = y(out(names[i]));
      max_abs[i] = std::max(max_abs[i], std::abs(lin));
      max_err[i] = std::max(max_err[i], std::abs(sim[i] - lin));
    }
    const auto kk = static_cast<std::size_t>(k);
    const Eigen::Vector2d u(iq[kk], -td[kk]);  // tau_ext_in = -tau_d (types.hpp)
    ASSERT_EQ(rig.write({iq[kk], td[kk]}), RigStatus::ok);
    x = m.A * x + m.B * u;
    u_prev = u;
  }
  // The exponential integrator is the ZOH itself; RK4 with 4 substeps is within 1e-7.
  const double tol = GetParam() == SimIntegrator::exponential ? 1e-10 : 1e-7;
  for (int i = 0; i < 6; ++i) {
    EXPECT_GT(max_abs[i], 0.0) << names[i];
    EXPECT_LT(max_err[i], tol * max_abs[i]) << names[i] << " range " << max_abs[i];
  }
}
INSTANTIATE_TEST_SUITE_P(BothIntegrators, SimRigIdeal,
                         ::testing::Values(SimIntegrator::exponential, SimIntegrator::rk4));

// State after 20 ms of a smooth excitation with the current loop, the disturbance torque loop and
// the sensor lags on, against a 512-substep reference: halving the step divides the error by
// about 2^4. Coulomb friction is left out here: its regularised sign function turns over within
// microseconds when the velocity reverses, a near-discontinuity at which any fixed-step method
// drops to first order (the unilateral contact is another); the second half shows that with it
// the error still falls with the step, at a lower order.
std::array<double, 4> final_state(SimConfig c, int substeps) {
  c.substeps = substeps;
  if (substeps == 512) c.integrator = SimIntegrator::rk4;  // the reference
  SimRig rig(c, kTs);
  rig.activate();
  for (int k = 0; k < 160; ++k) {
    const double t = k * kTs;
    (void)rig.write({4.0 * std::sin(2.0 * std::numbers::pi * 60.0 * t), 3.0});
  }
  const auto& t = rig.truth();
  return {t.theta_m_rad, t.omega_m_rad_s, t.theta_l_rad, t.omega_l_rad_s};
}

double integration_error(const SimConfig& c, int substeps) {
  const auto ref = final_state(c, 512);
  const auto s = final_state(c, substeps);
  double e = 0.0;
  for (int i = 0; i < 4; ++i) e = std::max(e, std::abs(s[i] - ref[i]) / std::abs(ref[i]));
  return e;
}

TEST(SimRig, Rk4ConvergesWithFourthOrder) {
  SimConfig c = realistic();
  c.integrator = SimIntegrator::rk4;
  c.environment.mode = EnvironmentMode::bilateral;
  c.coulomb_Nm = 0.0;
  const double e4 = integration_error(c, 4);
  const double e8 = integration_error(c, 8);
  const double e16 = integration_error(c, 16);
  EXPECT_GT(e4 / e8, 14.0) << e4 << " " << e8;
  EXPECT_LT(e4 / e8, 22.0) << e4 << " " << e8;
  EXPECT_GT(e8 / e16, 14.0) << e8 << " " << e16;
  EXPECT_LT(e8 / e16, 18.0) << e8 << " " << e16;
  EXPECT_LT(e4, 1e-6);  // the default 4 substeps

  c.coulomb_Nm = realistic().coulomb_Nm;
  const double f4 = integration_error(c, 4);
  const double f16 = integration_error(c, 16);
  const double f64 = integration_error(c, 64);
  EXPECT_GT(f4 / f16, 4.0) << f4 << " " << f16;
  EXPECT_GT(f16 / f64, 4.0) << f16 << " " << f64;
  EXPECT_LT(f4, 1e-3);
}

// The exponential integrator is exact on the linear part (the realistic rig without Coulomb
// friction: current loop, disturbance loop, sensor lags, bilateral environment) whatever the
// step; with the friction it converges to the fine RK4 solution, at second order for small steps.
TEST(SimRig, ExponentialIntegratorIsExactOnTheLinearPartAndConvergesWithFriction) {
  SimConfig c = realistic();
  c.environment.mode = EnvironmentMode::bilateral;
  c.coulomb_Nm = 0.0;
  EXPECT_LT(integration_error(c, 1), 1e-11);
  EXPECT_LT(integration_error(c, 4), 1e-11);
  c.coulomb_Nm = realistic().coulomb_Nm;
  const double e4 = integration_error(c, 4);
  const double e16 = integration_error(c, 16);
  const double e64 = integration_error(c, 64);
  const double e256 = integration_error(c, 256);
  EXPECT_LT(e4, 1e-5);
  EXPECT_GT(e4 / e16, 4.0) << e4 << " " << e16;
  EXPECT_GT(e16 / e64, 4.0) << e16 << " " << e64;
  EXPECT_GT(e64 / e256, 12.0) << e64 << " " << e256;  // 16 for second order
}

std::vector<Sensors> run_samples(const SimConfig& c, int n) {
  SimRig rig(c, kTs);
  rig.activate();
  const auto iq = staircase(n, 50, 2.0, 3);
  std::vector<Sensors> samples(static_cast<std::size_t>(n));
  for (int k = 0; k < n; ++k) {
    (void)rig.read(samples[static_cast<std::size_t>(k)]);
    (void)rig.write({iq[static_cast<std::size_t>(k)], 0.5});
  }
  return samples;
}

TEST(SimRig, SameSeedGivesByteIdenticalSamples) {
  const SimConfig c = realistic();
  const auto a = run_samples(c, 3000);
  const auto b = run_samples(c, 3000);
  ASSERT_EQ(a.size(), b.size());
  EXPECT_EQ(std::memcmp(a.data(), b.data(), a.size() * sizeof(Sensors)), 0);
  SimConfig other = c;
  other.seed = 2;
  const auto d = run_samples(other, 3000);
  int differ = 0;
  for (std::size_t i = 0; i < a.size(); ++i) differ += a[i].tau_s_Nm != d[i].tau_s_Nm ? 1 : 0;
  EXPECT_GT(differ, 2900);
}

TEST(SimRig, ReadAndWriteDoNotAllocate) {
  SimRig rig(realistic(), kTs);
  rig.activate();
  Sensors s;
  test::AllocationGuard guard;
  for (int k = 0; k < 1000; ++k) {
    (void)rig.read(s);
    (void)rig.write({std::sin(k * 0.01), 0.1});
  }
  EXPECT_EQ(guard.allocations(), 0u);
}

TEST(SimRig, NotActiveAndNonFiniteCommandsAreReported) {
  SimRig rig(realistic(), kTs);
  Sensors s;
  EXPECT_EQ(rig.read(s), RigStatus::not_active);
  EXPECT_EQ(rig.write({}), RigStatus::not_active);
  rig.activate();
  EXPECT_EQ(rig.write({std::nan(""), 0.0}), RigStatus::fault);
  EXPECT_EQ(rig.read(s), RigStatus::ok);  // a rejected command leaves the plant untouched
}

// --- the realistic configuration differs from the ideal one in the expected ways ---

TEST(SimRigRealistic, CoulombFrictionHoldsTheMotorAgainstASmallCurrent) {
  SimConfig c = realistic();
  c.environment.mode = EnvironmentMode::none;
  const double iq = 0.5 * c.coulomb_Nm / c.plant.Kt_Nm_A;  // half the breakaway torque
  auto velocity_after = [&](const SimConfig& cc) {
    SimRig rig(cc, kTs);
    rig.activate();
    for (int k = 0; k < 800; ++k) (void)rig.write({iq, 0.0});
    return rig.truth().omega_m_rad_s;
  };
  // Regularised Coulomb: the motor creeps at w_eps / sqrt(3) where F_c w / |w|_eps = F_c / 2.
  EXPECT_NEAR(velocity_after(c), c.coulomb_velocity_rad_s / std::sqrt(3.0),
              0.05 * c.coulomb_velocity_rad_s);
  SimConfig ideal = c;
  ideal.ideal = true;
  // Without it the joint accelerates: K_t i t / (J_m + J_L / R_g^2) minus viscous losses.
  const double j = c.plant.Jm_kgm2 + c.load_inertia_kgm2() / (c.plant.Rg * c.plant.Rg);
  EXPECT_GT(velocity_after(ideal), 0.5 * c.plant.Kt_Nm_A * iq * 0.1 / j);
}

TEST(SimRigRealistic, SensorNoiseHasTheConfiguredStandardDeviation) {
  const SimConfig c = realistic();
  SimRig rig(c, kTs);
  rig.activate();
  const int n = 20000;
  double s1 = 0.0;
  double s2 = 0.0;
  double a2 = 0.0;
  double i2 = 0.0;
  for (int k = 0; k < n; ++k) {
    Sensors s;
    (void)rig.read(s);
    s1 += s.tau_s_Nm;
    s2 += s.tau_s_Nm * s.tau_s_Nm;
    a2 += s.a_l_rad_s2 * s.a_l_rad_s2;
    i2 += s.iq_A * s.iq_A;
    (void)rig.write({0.0, 0.0});
  }
  EXPECT_NEAR(s1 / n, 0.0, 5.0 * c.sensors.torque_noise_Nm / std::sqrt(n));
  EXPECT_NEAR(std::sqrt(s2 / n), c.sensors.torque_noise_Nm, 0.03 * c.sensors.torque_noise_Nm);
  EXPECT_NEAR(std::sqrt(a2 / n), c.sensors.accelerometer_noise_rad_s2,
              0.03 * c.sensors.accelerometer_noise_rad_s2);
  EXPECT_NEAR(std::sqrt(i2 / n), c.sensors.current_noise_A, 0.03 * c.sensors.current_noise_A);
}

TEST(SimRigRealistic, EncodersQuantiseAndVelocityIsEstimated) {
  const SimConfig c = realistic();
  SimRig rig(c, kTs);
  rig.activate();
  const double q = 2.0 * std::numbers::pi / static_cast<double>(c.sensors.encoder_counts);
  double max_velocity_error = 0.0;
  for (int k = 0; k < 2000; ++k) {
    (void)rig.write({1.0, 0.0});
    Sensors s;
    (void)rig.read(s);
    const auto& t = rig.truth();
    const double counts = s.theta_m_rad / q;
    EXPECT_NEAR(counts, std::round(counts), 1e-6);
    EXPECT_LE(s.theta_m_rad, t.theta_m_rad);
    EXPECT_GT(s.theta_m_rad, t.theta_m_rad - q);
    if (k > 1000)
      max_velocity_error =
          std::max(max_velocity_error, std::abs(s.omega_m_rad_s - t.omega_m_rad_s));
  }
  // The estimate follows the true velocity within a few counts per period, not exactly.
  EXPECT_GT(max_velocity_error, 0.0);
  EXPECT_LT(max_velocity_error, 4.0 * q / kTs);
}

TEST(SimRigRealistic, TorqueSensorLagsTheTrueTorque) {
  SimConfig c = realistic();
  c.sensors.torque_noise_Nm = 0.0;
  c.environment.mode = EnvironmentMode::bilateral;
  SimRig rig(c, kTs);
  rig.activate();
  // The measured torque is the true one through g/(s + g): check it against a first-order
  // filter of the true samples (exact for a constant input; the input varies within a period).
  const double a = 1.0 - std::exp(-c.sensors.torque_bandwidth_rad_s * kTs);
  double filtered = 0.0;
  double prev_true = 0.0;
  double max_lag = 0.0;
  for (int k = 0; k < 400; ++k) {
    (void)rig.write({2.0, 0.0});
    Sensors s;
    (void)rig.read(s);
    const double now = rig.truth().tau_s_Nm;
    filtered += a * (0.5 * (prev_true + now) - filtered);
    prev_true = now;
    max_lag = std::max(max_lag, std::abs(s.tau_s_Nm - now));
    EXPECT_NEAR(s.tau_s_Nm, filtered, 0.02 * std::abs(now) + 1e-3) << k;
  }
  EXPECT_GT(max_lag, 0.01);
}

TEST(SimRigRealistic, UnilateralEnvironmentNeverPullsAndBilateralDoes) {
  for (const auto mode : {EnvironmentMode::unilateral, EnvironmentMode::bilateral}) {
    SimConfig c = realistic();
    c.environment.mode = mode;
    SimRig rig(c, kTs);
    rig.activate();
    double min_te = 0.0;
    double max_te = 0.0;
    for (int k = 0; k < 4000; ++k) {
      // Push into the wall, then pull away from it.
      (void)rig.write({k < 2000 ? 1.0 : -1.0, 0.0});
      min_te = std::min(min_te, rig.truth().tau_e_Nm);
      max_te = std::max(max_te, rig.truth().tau_e_Nm);
    }
    EXPECT_GT(max_te, 1.0);
    if (mode == EnvironmentMode::unilateral) {
      EXPECT_EQ(min_te, 0.0);
    } else {
      EXPECT_LT(min_te, -1.0);
    }
  }
}

TEST(SimRigRealistic, ALoadThrownAtTheWallBouncesOff) {
  SimConfig c = realistic();
  c.environment.theta_c_rad = 0.01;
  SimRig rig(c, kTs);
  rig.activate();
  int contacts = 0;
  int separations = 0;
  bool was = false;
  double max_te = 0.0;
  for (int k = 0; k < 16000; ++k) {
    (void)rig.write({0.0, k < 160 ? 5.0 : 0.0});  // a 20 ms push toward the wall, then nothing
    const bool now = rig.truth().in_contact;
    contacts += (now && !was) ? 1 : 0;
    separations += (!now && was) ? 1 : 0;
    was = now;
    max_te = std::max(max_te, rig.truth().tau_e_Nm);
  }
  // No controller holds it: the wall throws the joint back, and friction stops it off the wall.
  EXPECT_GE(contacts, 1);
  EXPECT_EQ(separations, contacts);
  EXPECT_LT(rig.truth().theta_l_rad, c.environment.theta_c_rad);
  EXPECT_GT(max_te, 1.0);
}

TEST(SimRigRealistic, DriveSaturatesTheCurrent) {
  const SimConfig c = realistic();
  SimRig rig(c, kTs);
  rig.activate();
  double max_iq = 0.0;
  for (int k = 0; k < 400; ++k) {
    (void)rig.write({100.0, 0.0});
    max_iq = std::max(max_iq, rig.truth().iq_A);
  }
  EXPECT_LE(max_iq, c.max_current_A * (1.0 + 1e-12));
  EXPECT_GT(max_iq, 0.99 * c.max_current_A);
}

TEST(Rng, MatchesTheReferenceVectors) {
  std::uint64_t z = 1234567;
  const std::uint64_t splitmix[] = {6457827717110365317ULL, 3203168211198807973ULL,
                                    9817491932198370423ULL, 4593380528125082431ULL,
                                    16408922859458223821ULL};
  for (const auto v : splitmix) EXPECT_EQ(Rng::splitmix64(z), v);
  // xoshiro256** from the state {1, 2, 3, 4}.
  Rng r = Rng::from_state(1, 2, 3, 4);
  const std::uint64_t xoshiro[] = {11520ULL, 0ULL, 1509978240ULL, 1215971899390074240ULL};
  for (const auto v : xoshiro) EXPECT_EQ(r.next(), v);
}

TEST(Rng, GaussianHasUnitVarianceAndZeroMean) {
  Rng r(42);
  const int n = 200000;
  double s1 = 0.0;
  double s2 = 0.0;
  double s4 = 0.0;
  for (int i = 0; i < n; ++i) {
    const double g = r.gaussian();
    s1 += g;
    s2 += g * g;
    s4 += g * g * g * g;
  }
  EXPECT_NEAR(s1 / n, 0.0, 0.01);
  EXPECT_NEAR(s2 / n, 1.0, 0.01);
  EXPECT_NEAR(s4 / n, 3.0, 0.06);  // kurtosis of a normal distribution
}

// The ziggurat's three paths (boxes, wedges, tail beyond r) against the normal distribution
// function Phi(z) = erfc(-z / sqrt 2) / 2: each empirical frequency within 5 binomial standard
// deviations of its probability.
TEST(Rng, GaussianFollowsTheNormalDistributionIntoTheTail) {
  Rng rng(7);
  const int n = 2000000;
  const double z[] = {-3.0, -2.0, -1.0, -0.5, -0.1, 0.0, 0.3, 1.0, 1.5, 2.5, 3.0};
  int below[std::size(z)] = {};
  const double r = ZigguratTables::kR;  // where the ziggurat's tail starts
  int beyond_r_high = 0;
  int beyond_r_low = 0;
  int beyond_4_5 = 0;
  for (int k = 0; k < n; ++k) {
    const double g = rng.gaussian();
    for (std::size_t j = 0; j < std::size(z); ++j) below[j] += g <= z[j] ? 1 : 0;
    beyond_r_high += g > r ? 1 : 0;
    beyond_r_low += g < -r ? 1 : 0;
    beyond_4_5 += std::abs(g) > 4.5 ? 1 : 0;
  }
  auto expect_frequency = [](int count, double p, const char* what) {
    const double sigma = std::sqrt(p * (1.0 - p) / n);
    EXPECT_NEAR(static_cast<double>(count) / n, p, 5.0 * sigma) << what;
  };
  auto phi = [](double v) { return 0.5 * std::erfc(-v / std::numbers::sqrt2); };
  for (std::size_t j = 0; j < std::size(z); ++j) {
    expect_frequency(below[j], phi(z[j]), ("P(g <= " + std::to_string(z[j]) + ")").c_str());
  }
  expect_frequency(beyond_r_high, phi(-r), "P(g > r)");
  expect_frequency(beyond_r_low, phi(-r), "P(g < -r)");
  expect_frequency(beyond_4_5, 2.0 * phi(-4.5), "P(|g| > 4.5)");
  EXPECT_GT(beyond_4_5, 0);
}

}  // namespace
}  // namespace jointrig
