#include "rt_core/experiment/metrics.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

namespace jointrig {
namespace {

constexpr double kFs = 8000.0;

std::vector<double> sampled(double duration_s, const auto& f) {
  std::vector<double> v(static_cast<std::size_t>(duration_s * kFs));
  for (std::size_t k = 0; k < v.size(); ++k) v[k] = f(static_cast<double>(k) / kFs);
  return v;
}

TEST(StepMetrics, FirstOrderResponseHasItsClosedFormRiseAndSettlingTimes) {
  const double tau = 0.02;
  const double t0 = 0.1;
  const auto y = sampled(
      1.0, [&](double t) { return t < t0 ? 0.5 : 0.5 + 4.0 * (1.0 - std::exp(-(t - t0) / tau)); });
  const auto m = step_metrics(y, y, kFs, {t0, 0.5, 4.5, 0.02, 0.05, 0.0}, true);
  EXPECT_NEAR(m.rise_time_s, tau * std::log(9.0), 2.0 / kFs);
  EXPECT_NEAR(m.settling_time_s, tau * std::log(50.0), 2.0 / kFs);
  EXPECT_DOUBLE_EQ(m.overshoot_pct, 0.0);
  EXPECT_NEAR(m.steady_state_error, 0.0, 1e-12);
  EXPECT_NEAR(m.peak_torsion_torque_Nm, 4.5, 1e-9);
  EXPECT_TRUE(m.stable);
}

TEST(StepMetrics, NoiseNeitherCountsAsOvershootNorKeepsTheResponseOutOfTheBand) {
  const double tau = 0.02;
  std::uint64_t z = 99;
  const auto y = sampled(1.0, [&](double t) {
    z = z * 6364136223846793005ULL + 1442695040888963407ULL;
    const double noise = 0.3 * (static_cast<double>(z >> 11) * 0x1.0p-53 - 0.5);  // +-0.15
    return (t < 0.1 ? 0.0 : 4.0 * (1.0 - std::exp(-(t - 0.1) / tau))) + noise;
  });
  const auto raw = step_metrics(y, y, kFs, {0.1, 0.0, 4.0, 0.02, 0.05, 0.0}, true);
  const auto smooth = step_metrics(y, y, kFs, {0.1, 0.0, 4.0, 0.02, 0.05, 0.004}, true);
  EXPECT_GT(raw.overshoot_pct, 3.0);             // the noise peaks (0.15 of 4)
  EXPECT_TRUE(std::isnan(raw.settling_time_s));  // never within +-0.08 for good
  // 32 samples average the noise down to a standard deviation of 0.015.
  EXPECT_LT(smooth.overshoot_pct, 2.0);
  EXPECT_NEAR(smooth.settling_time_s, tau * std::log(50.0), 0.01);
}

TEST(StepMetrics, SecondOrderOvershootAndOscillationFrequency) {
  const double zeta = 0.2;
  const double wn = 300.0;
  const double wd = wn * std::sqrt(1.0 - zeta * zeta);
  const auto y = sampled(1.0, [&](double t) {
    return 1.0 - std::exp(-zeta * wn * t) *
                     (std::cos(wd * t) + zeta / std::sqrt(1.0 - zeta * zeta) * std::sin(wd * t));
  });
  const auto m = step_metrics(y, y, kFs, {0.0, 0.0, 1.0, 0.02, 0.0, 0.0}, true);
  const double expected = 100.0 * std::exp(-std::numbers::pi * zeta / std::sqrt(1 - zeta * zeta));
  EXPECT_NEAR(m.overshoot_pct, expected, 0.05);
  EXPECT_NEAR(m.oscillation.frequency_rad_s, wd, 0.02 * wd);
  EXPECT_LT(m.oscillation.growth_rate_1_s, 0.0);
  EXPECT_TRUE(m.stable);
}

TEST(StepMetrics, GrowingOscillationIsUnstableWithItsGrowthRate) {
  const double sigma = 3.0;
  const double w = 400.0;
  const auto y = sampled(1.0, [&](double t) {
    return t < 0.1 ? 0.0 : 4.0 + 0.05 * std::exp(sigma * (t - 0.1)) * std::sin(w * (t - 0.1));
  });
  const auto m = step_metrics(y, y, kFs, {0.1, 0.0, 4.0, 0.02, 0.05}, true);
  EXPECT_NEAR(m.oscillation.growth_rate_1_s, sigma, 0.1);
  EXPECT_NEAR(m.oscillation.frequency_rad_s, w, 0.02 * w);
  EXPECT_FALSE(m.stable);
  EXPECT_TRUE(std::isnan(m.settling_time_s));
  // A run stopped by a limit is unstable whatever the record shows.
  const auto flat = sampled(1.0, [](double t) { return t < 0.1 ? 0.0 : 4.0; });
  EXPECT_FALSE(step_metrics(flat, flat, kFs, {0.1, 0.0, 4.0, 0.02, 0.05}, false).stable);
  EXPECT_TRUE(step_metrics(flat, flat, kFs, {0.1, 0.0, 4.0, 0.02, 0.05}, true).stable);
}

TEST(BackdriveMetrics, IdealInertiaIsZeroDecibelsAndHalfTheInertiaSixMore) {
  const double jl = 0.1552;
  const auto tau_d = sampled(4.0, [](double t) { return t >= 0.5 && t < 0.51 ? 5.0 : 0.0; });
  for (const double j : {jl, 0.5 * jl}) {
    std::vector<double> a_l(tau_d.size());
    for (std::size_t k = 0; k < a_l.size(); ++k) a_l[k] = tau_d[k] / j;  // a free inertia j
    const auto m =
        backdrive_metrics(a_l, tau_d, tau_d, kFs, {jl, 0.5, 2.0, 200.0, 0.5, 0.51, 0.0, 0.0});
    EXPECT_NEAR(m.gbf_low_db, 20.0 * std::log10(jl / j), 1e-6) << j;
    EXPECT_NEAR(m.gbf_low_kgm2_inv, 1.0 / j, 1e-6 / j);
    EXPECT_NEAR(m.residual_rms_rad_s2, 0.0, 1e-12);
    EXPECT_DOUBLE_EQ(m.impact_torque_Nm, 5.0);
  }
}

TEST(BackdriveMetrics, ResidualVibrationAndResonance) {
  const double jl = 0.1552;
  // A 2 ms pulse (its spectrum has no zero below 500 Hz), then a decaying 300 rad/s vibration.
  const auto tau_d = sampled(4.0, [](double t) { return t >= 0.5 && t < 0.502 ? 5.0 : 0.0; });
  std::vector<double> a_l(tau_d.size());
  for (std::size_t k = 0; k < a_l.size(); ++k) {
    const double t = static_cast<double>(k) / kFs;
    a_l[k] =
        tau_d[k] / jl +
        (t >= 0.502 ? 2.0 * std::exp(-3.0 * (t - 0.502)) * std::sin(300.0 * (t - 0.502)) : 0.0);
  }
  const auto m =
      backdrive_metrics(a_l, tau_d, tau_d, kFs, {jl, 0.5, 2.0, 200.0, 0.5, 0.502, 0.0, 0.0});
  EXPECT_NEAR(m.residual_frequency_rad_s, 300.0, 1.0);
  // RMS of 2 exp(-3 t) sin(300 t) over T = 3.498 s: sqrt(2 (1 - exp(-6 T)) / (6 T)).
  EXPECT_NEAR(m.residual_rms_rad_s2, std::sqrt(2.0 / (6.0 * 3.498)), 0.005);
  EXPECT_NEAR(m.resonance_frequency_rad_s, 300.0, 3.0);
  EXPECT_GT(m.resonance_peak_db, 6.0);
}

TEST(FrfIdentification, MapsTheFittedResponseToTwoInertiaParameters) {
  const double jm = 1.44e-4;
  const double jl = 0.1552;
  const double ks = 1.258e4;
  const double rg = 50.0;
  const double wa = std::sqrt(ks / jl);
  const double wr = std::sqrt(ks / (jm * rg * rg) + ks / jl);
  const double wm0 = std::sqrt(ks / (jm * rg * rg));
  ResonanceFit current{1.0 / jm, wa, 0.0, wr, 0.0};
  ResonanceFit disturbance{1.0 / jl, wm0, 0.0, wr, 0.0};
  for (const auto& [fit, input] :
       {std::pair{current, FrfInput::current}, std::pair{disturbance, FrfInput::disturbance}}) {
    const auto id = identify(fit, input, rg);
    EXPECT_NEAR(id.omega_a_rad_s, wa, 1e-9 * wa);
    EXPECT_NEAR(id.omega_r_rad_s, wr, 1e-9 * wr);
    EXPECT_NEAR(id.Jm_kgm2, jm, 1e-9 * jm);
    EXPECT_NEAR(id.Jl_kgm2, jl, 1e-9 * jl);
    EXPECT_NEAR(id.Ks_Nm_rad, ks, 1e-9 * ks);
  }
}

TEST(ContactMetrics, CountsContactsAndBouncesAndTimeToRest) {
  const double theta_c = 0.05;
  // Approach at 0.1 rad/s, touch at 0.5 s, bounce out to theta_c - 1 mrad, back in at 0.7 s,
  // then rest against the wall (penetration 0.2 mrad) from 0.9 s.
  auto theta = [&](double t) {
    if (t < 0.5) return theta_c - 0.1 * (0.5 - t);
    if (t < 0.6) return theta_c - 0.001 * std::sin(std::numbers::pi * (t - 0.5) / 0.1) + 1e-9;
    if (t < 0.7) return theta_c - 0.001 * std::sin(std::numbers::pi * (t - 0.6) / 0.1) * 0.0;
    if (t < 0.9) return theta_c + 0.0002 * (t - 0.7) / 0.2;
    return theta_c + 0.0002;
  };
  const auto th = sampled(2.0, theta);
  const auto tau =
      sampled(2.0, [](double t) { return t > 0.5 ? 3.0 * std::exp(-(t - 0.5)) : 0.0; });
  const std::vector<double> acc(th.size(), 0.0);
  const auto m = contact_metrics(th, tau, acc, kFs, {theta_c, 2e-5, 0.01, 0.1552});
  EXPECT_EQ(m.contacts, 2);
  EXPECT_EQ(m.bounces, 1);
  EXPECT_NEAR(m.first_contact_s, 0.5, 2.0 / kFs);
  EXPECT_NEAR(m.approach_velocity_rad_s, 0.1, 1e-6);
  EXPECT_NEAR(m.impact_torque_Nm, 3.0, 1e-3);
  EXPECT_TRUE(m.at_rest);
  EXPECT_NEAR(m.final_distance_rad, -0.0002, 1e-12);
  // The bounce leaves at 0.001 pi / 0.1 rad/s, seen through the 10 ms window: a little less.
  EXPECT_GT(m.rebound_velocity_rad_s, 0.025);
  EXPECT_LT(m.rebound_velocity_rad_s, 0.001 * std::numbers::pi / 0.1);
  EXPECT_NEAR(m.restitution, m.rebound_velocity_rad_s / m.approach_velocity_rad_s, 1e-12);
  EXPECT_NEAR(m.final_velocity_rad_s, 0.0, 1e-12);
  // The bounce moves faster than 0.01 rad/s until it ends at 0.6 s, seen through the 10 ms
  // velocity window; the creep afterwards (1 mrad/s) counts as rest.
  EXPECT_GT(m.time_to_rest_s, 0.1);
  EXPECT_LT(m.time_to_rest_s, 0.11);
}

TEST(ChannelValues, DerivesImpulsesAndExternalTorque) {
  Recording rec({"tau_s_Nm", "a_l_rad_s2"}, 4, 0.5);
  for (const auto& row : {std::array{1.0, 2.0}, std::array{2.0, 0.0}, std::array{3.0, -1.0}}) {
    rec.push(row);
  }
  PlantParams p;
  p.Jl_kgm2 = 0.25;
  EXPECT_EQ(channel_values(rec, "impulse_s_Nms", p), (std::vector<double>{0.0, 0.5, 1.5}));
  EXPECT_EQ(channel_values(rec, "tau_ext_est_Nm", p), (std::vector<double>{0.5, 2.0, 3.25}));
  EXPECT_EQ(channel_values(rec, "impulse_ext_Nms", p), (std::vector<double>{0.0, 0.25, 1.25}));
  EXPECT_THROW((void)channel_values(rec, "nope", p), std::invalid_argument);
}

}  // namespace
}  // namespace jointrig
