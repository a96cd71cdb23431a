#include "rt_core/experiment/frf.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "rt_core/linear/state_space.hpp"

namespace jointrig {
namespace {

constexpr double kFs = 8000.0;

// A discrete two-inertia-like system y/x = K (s^2 + 2 zz wz s + wz^2)/(s^2 + 2 zp wp s + wp^2),
// ZOH at 1/kFs, driven by a deterministic pseudo-random sequence.
struct Simulated {
  std::vector<double> x, y;
  StateSpace sys;  // the discrete system simulated
};
Simulated simulate(double k, double wz, double zz, double wp, double zp, std::size_t n) {
  // Controllable canonical form of (K s^2 + K 2 zz wz s + K wz^2) / (s^2 + a1 s + a0).
  const double a1 = 2.0 * zp * wp;
  const double a0 = wp * wp;
  const double b1 = k * 2.0 * zz * wz;
  const double b0 = k * wz * wz;
  Eigen::MatrixXd a(2, 2);
  a << 0, 1, -a0, -a1;
  Eigen::MatrixXd b(2, 1);
  b << 0, 1;
  Eigen::MatrixXd c(1, 2);
  c << b0 - k * a0, b1 - k * a1;
  Eigen::MatrixXd d(1, 1);
  d << k;
  const StateSpace sys = discretize_zoh(StateSpace(a, b, c, d), 1.0 / kFs);
  Simulated s;
  s.sys = sys;
  Eigen::Vector2d x = Eigen::Vector2d::Zero();
  std::uint64_t z = 12345;
  for (std::size_t i = 0; i < n; ++i) {
    z = z * 6364136223846793005ULL + 1442695040888963407ULL;
    const double u = static_cast<double>(z >> 11) * 0x1.0p-53 - 0.5;
    const double y = (sys.C * x)(0) + sys.D(0, 0) * u;
    x = sys.A * x + sys.B * u;
    s.x.push_back(u);
    s.y.push_back(y);
  }
  return s;
}

TEST(Frf, H1OfANoiseFreeLinearSystemIsItsResponseWithUnitCoherence) {
  // Well damped: with lightly damped modes the segments' leakage dominates (see the fit test).
  const auto s = simulate(2.0, 2.0 * std::numbers::pi * 40.0, 0.3, 2.0 * std::numbers::pi * 55.0,
                          0.4, 1 << 16);
  const auto r = h1_estimate(s.x, s.y, kFs, 4096, SpectralWindow::hann);
  ASSERT_EQ(r.frequency_hz.size(), 2048u);
  for (std::size_t i = 0; i < r.h.size(); ++i) {
    const double f = r.frequency_hz[i];
    if (f < 5.0 || f > 300.0) continue;
    const auto exact = s.sys.frequency_response(2.0 * std::numbers::pi * f)(0, 0);
    EXPECT_NEAR(std::abs(r.h[i] - exact), 0.0, 0.03 * std::abs(exact)) << f;  // leakage
    EXPECT_GT(r.coherence[i], 0.99) << f;
  }
}

TEST(Frf, FitRecoversResonanceAndAntiResonance) {
  const double wz = 2.0 * std::numbers::pi * 45.0;
  const double wp = 2.0 * std::numbers::pi * 54.0;
  const auto s = simulate(1.0 / 1.44e-4, wz, 0.01, wp, 0.015, 1 << 17);
  const auto r = h1_estimate(s.x, s.y, kFs, 8192, SpectralWindow::hann);
  const ResonanceFit fit = fit_resonance(r, 5.0, 200.0, 0.9);
  EXPECT_NEAR(fit.omega_z_rad_s, wz, 0.003 * wz);
  EXPECT_NEAR(fit.omega_p_rad_s, wp, 0.003 * wp);
  EXPECT_NEAR(fit.gain, 1.0 / 1.44e-4, 0.01 / 1.44e-4);
  EXPECT_NEAR(fit.zeta_p, 0.015, 0.005);
  const double dc = wz * wz / (wp * wp) / 1.44e-4;
  EXPECT_NEAR(fit.dc_gain(), dc, 0.01 * dc);
}

TEST(Frf, DftRatioOfAProportionalPairIsTheGain) {
  std::vector<double> x(5000);
  std::vector<double> y(5000);
  for (std::size_t i = 0; i < x.size(); ++i) {
    x[i] = i > 100 && i < 180 ? 1.0 : 0.0;
    y[i] = -6.44 * x[i];
  }
  const auto r = dft_ratio(x, y, kFs, {1.0, 2.0, 10.0});
  ASSERT_EQ(r.h.size(), 3u);
  for (const auto& h : r.h) EXPECT_NEAR(std::abs(h - std::complex<double>(-6.44, 0.0)), 0.0, 1e-9);
}

// The rule of h1_segment's doc comment: a requested L, halved while it does not fit the record;
// none requested, the largest power of two <= n/4 within [256, 16384].
TEST(Frf, SegmentIsTheRequestedOneHalvedToFitOrAQuarterOfTheRecord) {
  EXPECT_EQ(h1_segment(64000, 8192), 8192u);
  EXPECT_EQ(h1_segment(8193, 8192), 8192u);
  EXPECT_EQ(h1_segment(8192, 8192), 4096u);  // L must be shorter than the record
  EXPECT_EQ(h1_segment(5000, 8192), 4096u);
  EXPECT_EQ(h1_segment(100, 64), 64u);
  EXPECT_EQ(h1_segment(9, 64), 8u);
  EXPECT_EQ(h1_segment(8, 64), 8u);                               // never below 8 ...
  EXPECT_THROW((void)h1_segment(7, 64), std::invalid_argument);   // ... so a shorter record fails
  EXPECT_EQ(h1_segment(68000, 0), 16384u);                        // 68000 / 4 = 17000
  EXPECT_EQ(h1_segment(16000, 0), 2048u);                         // 4000
  EXPECT_EQ(h1_segment(16384, 0), 4096u);                         // exactly a quarter
  EXPECT_EQ(h1_segment(4000000, 0), 16384u);                      // capped
  EXPECT_EQ(h1_segment(300, 0), 256u);                            // raised to 256 ...
  EXPECT_THROW((void)h1_segment(255, 0), std::invalid_argument);  // ... which must fit
}

// The spec form cuts the records at ceil(start_s fs) and estimates in h1_segment's L.
TEST(Frf, SpecEstimateIsTheEstimateOfTheRecordFromStartInItsSegment) {
  const auto s =
      simulate(2.0, 2.0 * std::numbers::pi * 40.0, 0.3, 2.0 * std::numbers::pi * 55.0, 0.4, 40000);
  const H1Spec spec{0.5, 0, SpectralWindow::hann};
  const auto r = h1_estimate(s.x, s.y, kFs, spec);
  const std::span<const double> x(s.x);
  const std::span<const double> y(s.y);
  const auto want = h1_estimate(x.subspan(4000), y.subspan(4000), kFs, 8192, SpectralWindow::hann);
  ASSERT_EQ(r.h.size(), want.h.size());
  ASSERT_EQ(r.h.size(), 4096u);  // 36000 / 4 -> 8192
  for (std::size_t i = 0; i < r.h.size(); ++i) {
    EXPECT_EQ(r.frequency_hz[i], want.frequency_hz[i]);
    EXPECT_EQ(r.h[i], want.h[i]);
    EXPECT_EQ(r.coherence[i], want.coherence[i]);
  }
  EXPECT_EQ(first_index_at(0.5, kFs, 40000), 4000u);
  EXPECT_EQ(first_index_at(0.50001, kFs, 40000), 4001u);
  EXPECT_EQ(first_index_at(-1.0, kFs, 40000), 0u);
  EXPECT_EQ(first_index_at(10.0, kFs, 40000), 40000u);
}

TEST(Frf, RejectsBadInput) {
  std::vector<double> x(100, 0.0);
  std::vector<double> y(99, 0.0);
  EXPECT_THROW((void)h1_estimate(x, y, kFs, 64, SpectralWindow::hann), std::invalid_argument);
  EXPECT_THROW((void)h1_estimate(x, x, kFs, 60, SpectralWindow::hann), std::invalid_argument);
  EXPECT_THROW((void)fit_resonance(FrequencyResponse{}, 1.0, 10.0, 0.5), std::invalid_argument);
}

}  // namespace
}  // namespace jointrig
