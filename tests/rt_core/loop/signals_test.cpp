#include "rt_core/loop/signals.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <numbers>

#include "tests/support/alloc_counter.hpp"

namespace jointrig {
namespace {

TEST(Signals, StepPulseSquareRampHaveTheirShapes) {
  const Signal step = Signal::step(4.0, 0.1, 0.5);
  EXPECT_DOUBLE_EQ(step(0.0999), 0.5);
  EXPECT_DOUBLE_EQ(step(0.1), 4.5);
  EXPECT_DOUBLE_EQ(step.peak_abs(), 4.5);
  EXPECT_DOUBLE_EQ(step.end_s(), 0.1);

  const Signal pulse = Signal::pulse(-2.0, 1.0, 0.01);
  EXPECT_DOUBLE_EQ(pulse(0.999), 0.0);
  EXPECT_DOUBLE_EQ(pulse(1.005), -2.0);
  EXPECT_DOUBLE_EQ(pulse(1.0101), 0.0);
  EXPECT_DOUBLE_EQ(pulse.end_s(), 1.01);

  // Section 4.5.1: a square wave between 4 N m and 0.5 N m.
  const Signal square = Signal::square(4.0, 0.5, 1.0, 0.5, 0.2);
  EXPECT_DOUBLE_EQ(square(0.1), 0.0);
  EXPECT_DOUBLE_EQ(square(0.3), 4.0);
  EXPECT_DOUBLE_EQ(square(0.8), 0.5);
  EXPECT_DOUBLE_EQ(square(1.3), 4.0);
  EXPECT_DOUBLE_EQ(square.peak_abs(), 4.0);

  const Signal ramp = Signal::ramp(2.0, 1.0, 0.5);
  EXPECT_DOUBLE_EQ(ramp(0.5), 0.0);
  EXPECT_DOUBLE_EQ(ramp(1.25), 0.5);
  EXPECT_DOUBLE_EQ(ramp(3.0), 1.0);
  EXPECT_DOUBLE_EQ(ramp.peak_abs(), 1.0);
  EXPECT_TRUE(std::isinf(Signal::ramp(1.0, 0.0, 0.0).peak_abs()));
}

// The instantaneous frequency of a chirp is the derivative of its phase: count zero crossings.
int zero_crossings(const Signal& s, double t0, double t1) {
  int n = 0;
  double prev = s(t0);
  for (double t = t0; t < t1; t += 1e-6) {
    const double v = s(t);
    if ((prev < 0.0) != (v < 0.0)) ++n;
    prev = v;
  }
  return n;
}

TEST(Signals, ChirpsSweepFromF0ToF1) {
  const Signal lin = Signal::chirp(1.0, 10.0, 110.0, 0.0, 1.0, false);
  // Linear: cycles in [0, T] = (f0 + f1) / 2 * T = 60.
  EXPECT_NEAR(zero_crossings(lin, 0.0, 1.0), 120, 1);
  // Around t = 0.5 s the frequency is 60 Hz: 6 cycles in 0.1 s.
  EXPECT_NEAR(zero_crossings(lin, 0.45, 0.55), 12, 1);
  const Signal log = Signal::chirp(1.0, 1.0, 100.0, 0.0, 2.0, true);
  // Logarithmic: cycles = f0 T (k - 1) / ln k with k = 100.
  EXPECT_NEAR(zero_crossings(log, 0.0, 2.0) / 2.0, 2.0 * 99.0 / std::log(100.0), 1.0);
  EXPECT_DOUBLE_EQ(lin(1.0), 0.0);
  EXPECT_DOUBLE_EQ(lin(-0.1), 0.0);
}

TEST(Signals, SchroederMultisineHasTheRequestedPeakAndHarmonics) {
  const Signal m = Signal::multisine_schroeder(1.5, 2.0, 50.0, 0.5, 0.1, 0.0);
  ASSERT_EQ(m.tones().size(), 25u);  // 2, 4, ..., 50 Hz
  EXPECT_DOUBLE_EQ(m.tones().front().frequency_hz, 2.0);
  EXPECT_DOUBLE_EQ(m.tones().back().frequency_hz, 50.0);
  double peak = 0.0;
  for (double t = 0.1; t < 0.6; t += 1e-5) peak = std::max(peak, std::abs(m(t)));
  EXPECT_NEAR(peak, 1.5, 0.01);
  EXPECT_GE(m.peak_abs(), peak);
  EXPECT_NEAR(m(0.1 + 0.123), m(0.1 + 0.623), 1e-9);  // periodic in 0.5 s
  EXPECT_DOUBLE_EQ(m(0.05), 0.0);
  // Schroeder's phases keep the crest factor low: peak / rms well below sqrt(2 * 25).
  double s2 = 0.0;
  int n = 0;
  for (double t = 0.1; t < 0.6; t += 1e-5, ++n) s2 += m(t) * m(t);
  EXPECT_LT(peak / std::sqrt(s2 / n), 2.0);
}

TEST(Signals, SequencesRunSegmentsInTheirOwnTimeAndSumsAdd) {
  const Signal seq = Signal::sequence({{0.5, Signal::constant(1.0)},
                                       {0.5, Signal::ramp(4.0, 0.0, 0.0)},
                                       {0.0, Signal::step(-1.0, 0.25, 2.0)}});
  EXPECT_DOUBLE_EQ(seq(0.2), 1.0);
  EXPECT_DOUBLE_EQ(seq(0.75), 1.0);  // 4 * 0.25
  EXPECT_DOUBLE_EQ(seq(1.1), 2.0);
  EXPECT_DOUBLE_EQ(seq(1.3), 1.0);
  const Signal sum = Signal::sum({Signal::constant(0.5), Signal::pulse(1.0, 0.1, 0.1)});
  EXPECT_DOUBLE_EQ(sum(0.15), 1.5);
  EXPECT_DOUBLE_EQ(sum(0.3), 0.5);
  EXPECT_DOUBLE_EQ(sum.peak_abs(), 1.5);
}

TEST(Signals, EvaluationDoesNotAllocate) {
  const Signal s = Signal::sum({Signal::multisine_schroeder(1.0, 1.0, 20.0, 1.0, 0.0, 0.0),
                                Signal::chirp(1.0, 1.0, 50.0, 0.0, 1.0, true),
                                Signal::sequence({{0.1, Signal::square(1, 0, 0.01, 0.5, 0)},
                                                  {0.0, Signal::pulse(1, 0.1, 0.1)}})});
  test::AllocationGuard guard;
  double acc = 0.0;
  for (int k = 0; k < 1000; ++k) acc += s(k * 1e-3);
  EXPECT_EQ(guard.allocations(), 0u);
  EXPECT_TRUE(std::isfinite(acc));
}

// The one-period table of a periodic multisine (tabulated()): on the sample grid it is the sum of
// sines up to rounding, in every period; off the grid, and for a period that is not a whole
// number of samples, it is the sum itself; sums and sequences tabulate their parts; reading the
// table does not allocate.
TEST(Signals, ATabulatedMultisineIsTheSumOfItsSines) {
  const double ts = 1.25e-4;  // 8 kHz; 0.064 s is 512 samples
  const Signal m = Signal::multisine_schroeder(0.3, 2.0, 250.0, 0.064, 0.0, 0.0, 0.1);
  const Signal t = m.tabulated(ts);
  double worst = 0.0;
  int differing = 0;
  for (int k = 0; k < 5 * 512; ++k) {
    const double x = static_cast<double>(k) * ts;
    worst = std::max(worst, std::abs(t(x) - m(x)));
    differing += t(x) != m(x) ? 1 : 0;
  }
  EXPECT_LT(worst, 1e-12);
  EXPECT_GT(differing, 0);  // later periods do read the table (it is not the same arithmetic)
  EXPECT_EQ(t(0.5 * ts), m(0.5 * ts));  // off the grid: computed
  EXPECT_EQ(t(-ts), m(-ts));
  // 0.0641 s is 512.8 samples: no table, bit for bit the sum.
  const Signal odd = Signal::multisine_schroeder(0.3, 20.0, 250.0, 0.0641, 0.0, 0.0);
  const Signal odd_t = odd.tabulated(ts);
  for (int k = 0; k < 2000; ++k) EXPECT_EQ(odd_t(k * ts), odd(k * ts));
  const Signal sum = Signal::sum({m, Signal::ramp(1.0, 0.0, 0.3)}).tabulated(ts);
  test::AllocationGuard guard;
  double acc = 0.0;
  for (int k = 0; k < 2000; ++k) {
    const double x = static_cast<double>(k) * ts;
    acc += sum(x) - m(x) - std::min(x, 0.3);
  }
  EXPECT_EQ(guard.allocations(), 0u);
  EXPECT_LT(std::abs(acc), 1e-9);
}

TEST(Signals, BadParametersAreNamed) {
  auto message = [](auto f) {
    try {
      f();
    } catch (const std::invalid_argument& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  EXPECT_NE(message([] { (void)Signal::pulse(1.0, 0.0, -1.0); }).find("signal.width_s"),
            std::string::npos);
  EXPECT_NE(message([] { (void)Signal::step(std::nan(""), 0.0); }).find("signal.amplitude"),
            std::string::npos);
  EXPECT_NE(message([] { (void)Signal::chirp(1, 0.0, 10, 0, 1, true); }).find("signal.f0_hz"),
            std::string::npos);
  EXPECT_NE(message([] { (void)Signal::square(1, 0, 1, 1.5, 0); }).find("signal.duty"),
            std::string::npos);
}

}  // namespace
}  // namespace jointrig
