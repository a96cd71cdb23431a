#include "rt_core/analysis/loop_cut.hpp"

#include <gtest/gtest.h>

#include "rt_core/analysis/frequency_response.hpp"
#include "rt_core/analysis/margins.hpp"

namespace jointrig::analysis {
namespace {

StateSpace first_order(double k, double a) {
  Eigen::MatrixXd A(1, 1), B(1, 1), C(1, 1), D(1, 1);
  A << -a;
  B << 1.0;
  C << k;
  D << 0.0;
  return {A, B, C, D};
}

// An integral controller around a first-order plant, written with the controllers' convention:
// the feedback entering the integral path's error sum is "loop_feedback".
//   e = ref - loop_feedback,  u = (ki / s) e,  y = k/(s + a) u,  loop_feedback = y.
// Open loop: L = ki k / (s (s + a)); closed loop y / ref = L / (1 + L).
Diagram integral_loop(double ki, double k, double a) {
  Diagram d;
  d.input("ref");
  d.sum("e", {{1.0, "ref"}, {-1.0, "loop_feedback"}});
  d.block("integral", first_order(ki, 0.0), {"e"}, {"u"});
  d.block("plant", first_order(k, a), {"u"}, {"y"});
  d.gain("loop_feedback", 1.0, "y");
  d.output("y");
  return d;
}

TEST(LoopCut, OpenLoopAtLoopFeedbackGivesGopWithGclEqualGopOverOnePlusGop) {
  const double ki = 30.0, k = 4.0, a = 20.0;
  const Diagram d = integral_loop(ki, k, a);
  const StateSpace l = open_loop(d, "loop_feedback");
  const FrequencyResponse fl(l);
  const FrequencyResponse fcl(d.linear_model());
  for (const double w : logspace(0.1, 1e4, 25)) {
    const std::complex<double> s(0.0, w);
    const std::complex<double> expected = ki * k / (s * (s + a));
    const std::complex<double> got = fl.siso_at(w);
    EXPECT_LT(std::abs(got - expected), 1e-9 * std::abs(expected)) << w;
    const std::complex<double> cl = fcl.siso_at(w);
    EXPECT_LT(std::abs(cl - got / (1.0 + got)), 1e-9 * std::abs(cl)) << w;
  }
}

TEST(LoopCut, DiscreteCutUsesZohBlocks) {
  const Diagram d = integral_loop(30.0, 4.0, 20.0);
  const double ts = 1e-3;
  const StateSpace l = open_loop(d, "loop_feedback", ts);
  EXPECT_TRUE(l.is_discrete());
  // Each block is ZOH-discretised on its own, as the tick runs them:
  // L(z) = ki Ts / (z - 1) * k (1 - e^(-a Ts)) / (a (z - e^(-a Ts))).
  const FrequencyResponse fl(l);
  for (const double w : logspace(0.1, 3000.0, 20)) {
    const std::complex<double> z = std::exp(std::complex<double>(0.0, w * ts));
    const double e = std::exp(-20.0 * ts);
    const auto expected = 30.0 * ts / (z - 1.0) * 4.0 * (1.0 - e) / (20.0 * (z - e));
    EXPECT_LT(std::abs(fl.siso_at(w) - expected), 1e-9 * std::abs(expected)) << w;
  }
  // Closing the discrete open loop gives the discrete closed loop.
  const FrequencyResponse fcl(d.linear_model(ts));
  for (const double w : logspace(0.1, 3000.0, 20)) {
    const auto got = fl.siso_at(w);
    EXPECT_LT(std::abs(fcl.siso_at(w) - got / (1.0 + got)), 1e-9 * std::abs(got / (1.0 + got)));
  }
}

TEST(LoopCut, UnknownOrUnusedSignalIsAnError) {
  const Diagram d = integral_loop(30.0, 4.0, 20.0);
  EXPECT_THROW((void)open_loop(d, "nope"), std::invalid_argument);
  EXPECT_THROW((void)open_loop(d, "ref"), std::invalid_argument);  // an input, not produced
  Diagram e = d;
  e.gain("unused", 2.0, "y");
  EXPECT_THROW((void)open_loop(e, "unused"), std::invalid_argument);
}

TEST(LoopCut, AddInputSumsIntoEveryConsumer) {
  Diagram d;
  d.input("x");
  d.gain("y", 3.0, "x");
  d.gain("z", 2.0, "y");
  d.output("z");
  d.output("y");
  const StateSpace s = add_input(d, "y", "v", 0.5).linear_model();
  ASSERT_EQ(s.inputs(), 2);
  EXPECT_DOUBLE_EQ(s.D(0, 0), 6.0);
  EXPECT_DOUBLE_EQ(s.D(0, 1), 1.0);  // z = 2 (y + 0.5 v)
  EXPECT_DOUBLE_EQ(s.D(1, 1), 0.0);  // the signal y itself is unchanged
}

// The classic k / (s (s + 1)(s + 2)) loop: phase crossover at sqrt(2) rad/s where |L| = k/6;
// with k = 3: GM = 20 log10 2 = 6.02 dB. With k = 12: GM = -6.02 dB (unstable).
TEST(Margins, ThirdOrderLoopGainMarginSignedAndPhaseMargin) {
  for (const double k : {3.0, 12.0}) {
    Eigen::MatrixXd A(3, 3), B(3, 1), C(1, 3), D(1, 1);
    A << 0, 1, 0, 0, 0, 1, 0, -2, -3;
    B << 0, 0, 1;
    C << k, 0, 0;
    D << 0;
    const StateSpace l(A, B, C, D);
    const auto m = margins(l, logspace(0.01, 100.0, 400));
    ASSERT_EQ(m.phase_crossovers.size(), 1u);
    ASSERT_TRUE(m.gain_margin);
    EXPECT_NEAR(m.gain_margin->omega_rad_s, std::sqrt(2.0), 1e-9);
    EXPECT_NEAR(m.gain_margin->margin, 20.0 * std::log10(6.0 / k), 1e-9);
    ASSERT_EQ(m.gain_crossovers.size(), 1u);
    const double wc = m.phase_margin->omega_rad_s;
    const std::complex<double> s(0.0, wc);
    EXPECT_NEAR(std::abs(k / (s * (s + 1.0) * (s + 2.0))), 1.0, 1e-9);
    const double pm = 180.0 - 90.0 - std::atan(wc) * 180.0 / std::numbers::pi -
                      std::atan(wc / 2.0) * 180.0 / std::numbers::pi;
    EXPECT_NEAR(m.phase_margin->margin, pm, 1e-7);
    EXPECT_EQ(m.phase_margin->margin<0.0, k> 6.0);
  }
}

// L = (s + 1)^2 / s^3 * 1e4 / (s^2 + 100 s + 1e4): the phase rises from -270 deg through
// -180 deg at w = 1 (where |L| is about 2: GM = -6 dB, conditionally stable) and falls back
// through -180 deg near the fast pole pair (large positive GM). Both crossovers are reported; the
// headline is the lowest-frequency one, here also the one with the smallest |margin|.
TEST(Margins, ReportsEveryCrossoverAndHeadlinesTheSmallest) {
  Diagram d;
  d.input("u");
  Eigen::MatrixXd a3(3, 3), b3(3, 1), c3(1, 3), d3(1, 1);
  a3 << 0, 1, 0, 0, 0, 1, 0, 0, 0;  // 1/s^3
  b3 << 0, 0, 1;
  c3 << 1, 2, 1;  // (s + 1)^2
  d3 << 0;
  d.block("a", StateSpace(a3, b3, c3, d3), {"u"}, {"x"});
  Eigen::MatrixXd a2(2, 2), b2(2, 1), c2(1, 2), d2(1, 1);
  a2 << 0, 1, -1e4, -100;  // 1e4 / (s^2 + 100 s + 1e4)
  b2 << 0, 1;
  c2 << 1e4, 0;
  d2 << 0;
  d.block("b", StateSpace(a2, b2, c2, d2), {"x"}, {"y"});
  d.output("y");
  const StateSpace l = d.linear_model();
  const auto m = margins(l, logspace(0.01, 1e4, 2000));
  ASSERT_EQ(m.phase_crossovers.size(), 2u);
  const auto& low = m.phase_crossovers[0];
  const auto& high = m.phase_crossovers[1];
  const auto lw = FrequencyResponse(l).siso_at(low.omega_rad_s);
  EXPECT_LT(std::abs(lw.imag()), 1e-9 * std::abs(lw));  // on the negative real axis
  EXPECT_LT(lw.real(), 0.0);
  EXPECT_NEAR(low.omega_rad_s, 1.0, 0.02);
  EXPECT_LT(low.margin, -5.5);
  EXPECT_GT(high.margin, 20.0);
  ASSERT_TRUE(m.gain_margin);
  EXPECT_DOUBLE_EQ(m.gain_margin->margin, low.margin);
  EXPECT_DOUBLE_EQ(m.gain_margin->omega_rad_s, low.omega_rad_s);
  ASSERT_TRUE(m.smallest_gain_margin);
  EXPECT_DOUBLE_EQ(m.smallest_gain_margin->margin, low.margin);
}

// An undamped zero pair on the imaginary axis makes the phase jump by 180 deg where |L| = 0:
// that is no phase crossover, however the grid falls. L = 100 (s^2 + 50^2) / (s (s + 10)^3).
TEST(Margins, PhaseJumpAtUndampedZeroIsNoCrossover) {
  Diagram d;
  d.input("u");
  Eigen::MatrixXd a(4, 4), b(4, 1), c(1, 4), dd(1, 1);
  // Controllable canonical form of 1 / (s^4 + 30 s^3 + 300 s^2 + 1000 s).
  a << 0, 1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, -1000, -300, -30;
  b << 0, 0, 0, 1;
  c << 100 * 2500.0, 0, 100.0, 0;  // 100 (s^2 + 2500)
  dd << 0;
  const StateSpace l(a, b, c, dd);
  for (const int points : {50, 333, 1000, 4000}) {
    // The phase -90 - 3 atan(w/10) passes -180 deg once, at w = 10 tan(30 deg); at 50 rad/s
    // it jumps from -326 to -146 deg (|L| = 0), which is no crossover; above, it tends to -180
    // from above without reaching it.
    const auto m = margins(l, logspace(0.1, 1e4, points));
    ASSERT_EQ(m.phase_crossovers.size(), 1u) << points;
    EXPECT_NEAR(m.phase_crossovers[0].omega_rad_s, 10.0 * std::tan(std::numbers::pi / 6.0), 1e-9);
  }
  const auto z = siso_zeros(l);
  ASSERT_EQ(z.size(), 2u);
  for (const auto& x : z) {
    EXPECT_NEAR(x.real(), 0.0, 1e-6);
    EXPECT_NEAR(std::abs(x.imag()), 50.0, 1e-6);
  }
}

}  // namespace
}  // namespace jointrig::analysis
