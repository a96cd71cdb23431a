#include "rt_core/loop/oscillation_detector.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "tests/support/alloc_counter.hpp"

namespace jointrig {
namespace {

constexpr double kTs = 125e-6;

OscillationDetector::Params params() {
  OscillationDetector::Params p;
  p.period_s = kTs;
  p.hysteresis = 0.5;
  return p;
}

// Samples x(t) until the detector fires; returns the time of the trip, or -1.
double trip_time(OscillationDetector& d, double seconds, double (*x)(double)) {
  for (int i = 0; i < static_cast<int>(seconds / kTs); ++i) {
    if (d.step(x(i * kTs))) return i * kTs;
  }
  return -1.0;
}

// A pure exponential growth 2x per cycle at 50 Hz from 0.1: the signal exceeds h = 0.5 from
// about t1 = log2(5) cycles; the detector needs 2 seeding half-cycles and 4 growing ones, so it
// fires about 3 cycles after t1 (within one cycle either way), long before 20 cycles.
TEST(OscillationDetector, FiresAboutSixHalfCyclesAfterTheOscillationExceedsTheHysteresis) {
  OscillationDetector d(params());
  const double t = trip_time(d, 1.0, [](double t) {
    return 0.1 * std::exp(std::log(2.0) * 50.0 * t) * std::sin(2 * std::numbers::pi * 50.0 * t);
  });
  const double t1 = std::log2(5.0) / 50.0;
  ASSERT_GT(t, 0.0);
  EXPECT_NEAR(t, t1 + 3.0 / 50.0, 1.0 / 50.0);
  EXPECT_TRUE(d.unstable());
  EXPECT_GT(d.trip_peak(), 0.5);
}

TEST(OscillationDetector, DecayingOscillationNeverFires) {
  OscillationDetector d(params());
  EXPECT_LT(trip_time(d, 2.0,
                      [](double t) {
                        return 20.0 * std::exp(-10.0 * t) *
                               std::sin(2 * std::numbers::pi * 30.0 * t);
                      }),
            0.0);
}

// Growth just below the ratio (1.05 < 1.1 per cycle) is not declared; just above (1.15) is.
TEST(OscillationDetector, GrowthRatioIsTheThreshold) {
  {
    OscillationDetector d(params());
    EXPECT_LT(trip_time(d, 3.0,
                        [](double t) {
                          return std::exp(std::log(1.05) * 20.0 * t) *
                                 std::sin(2 * std::numbers::pi * 20.0 * t);
                        }),
              0.0);
  }
  {
    OscillationDetector d(params());
    EXPECT_GT(trip_time(d, 3.0,
                        [](double t) {
                          return std::exp(std::log(1.15) * 20.0 * t) *
                                 std::sin(2 * std::numbers::pi * 20.0 * t);
                        }),
              0.0);
  }
}

// Below the hysteresis nothing is a half-cycle, however it grows.
TEST(OscillationDetector, OscillationBelowHysteresisIsIgnored) {
  OscillationDetector d(params());
  EXPECT_LT(trip_time(d, 1.0,
                      [](double t) {
                        return 0.45 * (1.0 - std::exp(-5.0 * t)) *
                               std::sin(2 * std::numbers::pi * 50.0 * t);
                      }),
            0.0);
}

TEST(OscillationDetector, LatchesUntilResetAndCanBeDisabled) {
  OscillationDetector d(params());
  auto growing = [](double t) {
    return 0.1 * std::exp(std::log(2.0) * 50.0 * t) * std::sin(2 * std::numbers::pi * 50.0 * t);
  };
  ASSERT_GT(trip_time(d, 1.0, growing), 0.0);
  EXPECT_TRUE(d.step(0.0));
  d.reset();
  EXPECT_FALSE(d.unstable());
  EXPECT_FALSE(d.step(0.0));

  OscillationDetector::Params p = params();
  p.enabled = false;
  OscillationDetector off(p);
  EXPECT_LT(trip_time(off, 1.0, growing), 0.0);
}

TEST(OscillationDetector, StepAllocatesNothing) {
  OscillationDetector d(params());
  test::AllocationGuard guard;
  for (int i = 0; i < 10000; ++i) d.step(std::sin(i * 0.05) * (1 + i * 1e-3));
  EXPECT_EQ(guard.allocations(), 0u);
}

TEST(OscillationDetector, InvalidParamsNameTheField) {
  OscillationDetector::Params p = params();
  p.growth_ratio = 1.0;
  try {
    OscillationDetector d(p);
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("instability.growth_ratio"), std::string::npos);
  }
  p = params();
  p.hysteresis = 0.0;
  EXPECT_THROW(OscillationDetector{p}, std::invalid_argument);
}

}  // namespace
}  // namespace jointrig
