// LowPass (g / (s + g)) and Integrator (k / s): the continuous model, the ZOH discretisation
// against the closed-form sampled solutions, no allocation in step(), and parameter validation.

#include <gtest/gtest.h>

#include <cmath>
#include <complex>
#include <limits>
#include <numbers>
#include <stdexcept>
#include <string>

#include "rigs/sim/rng.hpp"
#include "rt_core/blocks/integrator.hpp"
#include "rt_core/blocks/low_pass.hpp"
#include "tests/support/alloc_counter.hpp"

namespace jointrig {
namespace {

constexpr double kTs = 125e-6;

std::string error_of(const auto& make) {
  try {
    make();
  } catch (const std::invalid_argument& e) {
    return e.what();
  }
  return "accepted";
}

// x' = -g x + g u, y = x: |G(j g)| = 1/sqrt(2) at -45 deg, G(0) = 1.
TEST(LowPass, ModelIsFirstOrderLag) {
  const double g = 6280.0;
  const StateSpace m = LowPass::model({g});
  EXPECT_DOUBLE_EQ(m.A(0, 0), -g);
  EXPECT_DOUBLE_EQ(m.B(0, 0), g);
  EXPECT_DOUBLE_EQ(m.C(0, 0), 1.0);
  EXPECT_DOUBLE_EQ(m.D(0, 0), 0.0);
  const std::complex<double> at_g = m.frequency_response(g)(0, 0);
  EXPECT_NEAR(std::abs(at_g), 1.0 / std::sqrt(2.0), 1e-12);
  EXPECT_NEAR(std::arg(at_g), -std::numbers::pi / 4.0, 1e-12);
  EXPECT_NEAR(std::abs(m.frequency_response(1e-3)(0, 0)), 1.0, 1e-9);
}

// ZOH: y[k+1] = a y[k] + (1 - a) u[k] with a = exp(-g Ts), exact for inputs held over the
// period; its unit step response is y[k] = 1 - exp(-g k Ts), with y[0] = 0 (no feedthrough).
TEST(LowPass, ZohMatchesTheSampledClosedForm) {
  const double g = 350.0;
  LowPass f({g}, kTs);
  for (int k = 0; k < 400; ++k) {
    EXPECT_NEAR(f.step(1.0), 1.0 - std::exp(-g * k * kTs), 1e-12) << k;
  }
  // A staircase of random levels against the recursion with a = exp(-g Ts).
  f.reset();
  Rng rng(5);
  const double a = std::exp(-g * kTs);
  double y = 0.0;
  for (int k = 0; k < 2000; ++k) {
    const double u = 2.0 * rng.uniform() - 1.0;
    EXPECT_NEAR(f.step(u), y, 1e-12) << k;
    y = a * y + (1.0 - a) * u;
  }
  f.reset();
  EXPECT_DOUBLE_EQ(f.step(5.0), 0.0);  // reset clears the state
}

TEST(LowPass, StepDoesNotAllocate) {
  LowPass f({628.0}, kTs);
  double sum = 0.0;
  test::AllocationGuard guard;
  for (int k = 0; k < 1000; ++k) sum += f.step(std::sin(0.01 * k));
  EXPECT_EQ(guard.allocations(), 0u);
  EXPECT_TRUE(std::isfinite(sum));
}

TEST(LowPass, RejectsBadBandwidthNamingIt) {
  for (const double g : {0.0, -1.0, std::numeric_limits<double>::quiet_NaN(),
                         std::numeric_limits<double>::infinity()}) {
    const std::string e = error_of([&] { LowPass f({g}, kTs); });
    EXPECT_EQ(e.rfind("low_pass.bandwidth_rad_s must be positive", 0), 0u) << g << ": " << e;
    EXPECT_THROW((void)LowPass::model({g}), std::invalid_argument);
  }
  EXPECT_THROW(LowPass({100.0}, 0.0), std::invalid_argument);  // a continuous "discretisation"
}

// x' = k u, y = x: G(j w) = k / (j w).
TEST(Integrator, ModelIsKOverS) {
  const double k = 2.5;
  const StateSpace m = Integrator::model({k});
  for (const double w : {0.1, 1.0, 100.0}) {
    const std::complex<double> g = m.frequency_response(w)(0, 0);
    EXPECT_NEAR(std::abs(g - k / std::complex<double>(0.0, w)), 0.0, 1e-12 * k / w) << w;
  }
}

// ZOH of k/s is exact rectangle integration of held inputs: y[n] = k Ts sum_{j<n} u[j]; y[n] is
// the integral of the earlier inputs only (step() returns y before integrating u). A negative
// gain integrates with the sign reversed.
TEST(Integrator, ZohIsTheSumOfTheHeldInputs) {
  for (const double k : {1.0, -0.5, 80.54}) {
    Integrator integ({k}, kTs);
    Rng rng(9);
    double sum = 0.0;
    for (int n = 0; n < 3000; ++n) {
      const double u = 2.0 * rng.uniform() - 1.0;
      EXPECT_NEAR(integ.step(u), k * kTs * sum, 1e-12 * (1.0 + std::abs(k * kTs * sum))) << n;
      sum += u;
    }
    integ.reset();
    EXPECT_DOUBLE_EQ(integ.step(1.0), 0.0);
    EXPECT_NEAR(integ.step(1.0), k * kTs, 1e-15 * std::abs(k));  // a ramp of slope k
  }
}

TEST(Integrator, StepDoesNotAllocate) {
  Integrator integ({1.0}, kTs);
  double y = 0.0;
  test::AllocationGuard guard;
  for (int n = 0; n < 1000; ++n) y = integ.step(1.0);
  EXPECT_EQ(guard.allocations(), 0u);
  EXPECT_NEAR(y, 999 * kTs, 1e-12);
}

TEST(Integrator, RejectsNonFiniteGainNamingIt) {
  for (const double k :
       {std::numeric_limits<double>::quiet_NaN(), std::numeric_limits<double>::infinity()}) {
    const std::string e = error_of([&] { Integrator i({k}, kTs); });
    EXPECT_EQ(e.rfind("integrator.gain must be finite", 0), 0u) << e;
  }
}

}  // namespace
}  // namespace jointrig
