#include "rt_core/analysis/stability.hpp"

#include <gtest/gtest.h>

#include "rt_core/analysis/frequency_response.hpp"
#include "rt_core/analysis/robustness.hpp"

namespace jointrig::analysis {
namespace {

StateSpace diagonal(std::vector<double> poles, double period_s = 0.0) {
  const auto n = static_cast<Eigen::Index>(poles.size());
  Eigen::MatrixXd a = Eigen::MatrixXd::Zero(n, n);
  for (Eigen::Index i = 0; i < n; ++i) a(i, i) = poles[static_cast<std::size_t>(i)];
  return {a, Eigen::MatrixXd::Ones(n, 1), Eigen::MatrixXd::Ones(1, n), Eigen::MatrixXd::Zero(1, 1),
          period_s};
}

TEST(PoleReport, ClassifiesContinuousAndDiscrete) {
  EXPECT_TRUE(pole_report(diagonal({-1.0, -300.0})).stable);
  const auto u = pole_report(diagonal({-1.0, 0.5}));
  EXPECT_FALSE(u.stable);
  EXPECT_FALSE(u.marginal);
  EXPECT_DOUBLE_EQ(u.worst, 0.5);
  const auto m = pole_report(diagonal({-1e3, 1e-12}));  // rounding noise around a zero pole
  EXPECT_FALSE(m.stable);
  EXPECT_TRUE(m.marginal);
  EXPECT_TRUE(pole_report(diagonal({0.5, -0.9}, 1e-3)).stable);
  EXPECT_FALSE(pole_report(diagonal({1.01, 0.2}, 1e-3)).stable);
  // A repeated pole at 0 (a free load's rigid-body mode) splits by about sqrt(eps |A|) once
  // the Jordan block is hidden by a rotation.
  Eigen::MatrixXd jordan(3, 3);
  jordan << 0, 1, 0, 0, 0, 1e4, 0, 0, -3e3;
  const Eigen::MatrixXd q = Eigen::HouseholderQR<Eigen::MatrixXd>(
                                (Eigen::MatrixXd(3, 3) << 1, 2, 3, -4, 5, 6, 7, -8, 9).finished())
                                .householderQ();
  const auto free =
      pole_report(StateSpace(q * jordan * q.transpose(), Eigen::MatrixXd::Ones(3, 1),
                             Eigen::MatrixXd::Ones(1, 3), Eigen::MatrixXd::Zero(1, 1)));
  EXPECT_GT(std::abs(free.poles[0]), 0.0);  // not exactly zero: rounding noise
  EXPECT_TRUE(free.marginal);
  const auto r = pole_report(diagonal({-300.0, -1.0}));
  ASSERT_EQ(r.poles.size(), 2u);
  EXPECT_DOUBLE_EQ(r.poles[0].real(), -1.0);  // sorted by |s|
}

TEST(KeBoundary, BisectsBothSides) {
  int calls = 0;
  const auto stable = [&](double r) {
    ++calls;
    return r > 0.0123 && r < 5.25;
  };
  const KeBoundary b = ke_boundary(stable, 1e-4, 1e4, 1e-9);
  ASSERT_TRUE(b.upper);
  ASSERT_TRUE(b.lower);
  EXPECT_NEAR(*b.upper, 5.25, 1e-7);
  EXPECT_NEAR(*b.lower, 0.0123, 1e-9);
  EXPECT_LT(calls, 200);
  const KeBoundary none = ke_boundary([](double) { return true; }, 1e-3, 1e3);
  EXPECT_FALSE(none.upper);
  EXPECT_FALSE(none.lower);
  EXPECT_TRUE(none.nominal_stable);
  EXPECT_EQ(none.anchor, 1.0);
  EXPECT_THROW((void)ke_boundary(stable, 2.0, 1e4), std::invalid_argument);
}

// A loop unstable at K_en is a result, not an error: never stable -> no anchor; stable only
// below K_en (a controller designed for the free load) -> the range found from below.
TEST(KeBoundary, UnstableAtNominalSearchesFromBelow) {
  const KeBoundary never = ke_boundary([](double) { return false; }, 1e-4, 1e4);
  EXPECT_FALSE(never.nominal_stable);
  EXPECT_FALSE(never.anchor);
  EXPECT_FALSE(never.upper);
  EXPECT_FALSE(never.lower);
  const KeBoundary low = ke_boundary([](double r) { return r < 0.37; }, 1e-4, 1e4, 1e-9);
  EXPECT_FALSE(low.nominal_stable);
  EXPECT_EQ(low.anchor, 1e-4);  // stable at the scan's first ratio
  EXPECT_FALSE(low.lower);      // down to min_ratio
  ASSERT_TRUE(low.upper);
  EXPECT_NEAR(*low.upper, 0.37, 1e-8);
  const KeBoundary band =
      ke_boundary([](double r) { return r > 0.01 && r < 0.2; }, 1e-4, 1e4, 1e-9);
  ASSERT_TRUE(band.anchor && band.lower && band.upper);
  EXPECT_GT(*band.anchor, 0.01);
  EXPECT_LT(*band.anchor, 0.2);
  EXPECT_NEAR(*band.lower, 0.01, 1e-9);
  EXPECT_NEAR(*band.upper, 0.2, 1e-8);
}

// L_n = k / (s (s + 1)) and L = 2 L_n: Delta = 1 at every frequency, so the small-gain ratio is
// |T| itself: T = k / (s^2 + s + k), zeta = 0.25 for k = 4, peak 1/(2 zeta sqrt(1 - zeta^2))
// = 2.07.
TEST(SmallGain, DoubledLoopGainHasDeltaOne) {
  const double k = 4.0;
  Eigen::MatrixXd a(2, 2), b(2, 1), c(1, 2), d(1, 1);
  a << 0, 1, 0, -1;
  b << 0, 1;
  c << k, 0;
  d << 0;
  const StateSpace ln(a, b, c, d);
  StateSpace lp = ln;
  lp.C *= 2.0;
  const auto w = logspace(0.01, 100.0, 2001);
  const SmallGain g = small_gain(ln, lp, w);
  double peak = 0.0;
  for (const double x : w) {
    const std::complex<double> s(0.0, x);
    const auto l = k / (s * (s + 1.0));
    peak = std::max(peak, std::abs(l / (1.0 + l)));
  }
  // The exact resonant peak of T = k / (s^2 + s + k), zeta = 1 / (2 sqrt(k)) = 0.25:
  // M_r = 1 / (2 zeta sqrt(1 - zeta^2)) at omega_r = sqrt(k) sqrt(1 - 2 zeta^2), found between the
  // grid points, so at least the sampled maximum.
  EXPECT_NEAR(g.worst_ratio, 1.0 / (0.5 * std::sqrt(1.0 - 0.0625)), 1e-12);
  EXPECT_NEAR(g.worst_omega_rad_s, 2.0 * std::sqrt(1.0 - 2.0 * 0.0625), 1e-6);
  EXPECT_GE(g.worst_ratio, peak);
  EXPECT_FALSE(g.worst_at_edge);
  EXPECT_FALSE(g.holds);  // the resonant peak of T exceeds 1
  for (const double x : g.inv_delta_dB) EXPECT_NEAR(x, 0.0, 1e-9);
  // A quarter of the change (L = 1.25 L_n, Delta = 0.25) passes: 0.25 * 2.07 < 1.
  lp.C = ln.C * 1.25;
  EXPECT_TRUE(small_gain(ln, lp, w).holds);
}

}  // namespace
}  // namespace jointrig::analysis
