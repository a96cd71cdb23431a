#include "rt_core/linear/diagram.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "rt_core/blocks/integrator.hpp"
#include "rt_core/blocks/low_pass.hpp"
#include "tests/support/alloc_counter.hpp"

namespace jointrig {
namespace {

// Unity feedback around an integrator with gain k: y/r = k / (s + k).
Diagram integrator_loop(double k) {
  Diagram d;
  d.input("r");
  d.sum("e", {{1.0, "r"}, {-1.0, "y"}});
  d.block("int", Integrator::model({k}), {"e"}, {"y"});
  d.output("y");
  return d;
}

TEST(Diagram, LinearModelOfFeedbackLoopIsFirstOrderLag) {
  const StateSpace sys = integrator_loop(50.0).linear_model();
  ASSERT_EQ(sys.states(), 1);
  EXPECT_NEAR(sys.A(0, 0), -50.0, 1e-12);
  const auto h = sys.frequency_response(50.0)(0, 0);
  EXPECT_NEAR(std::abs(h), 1.0 / std::sqrt(2.0), 1e-12);
}

// The runtime against the blocks stepped by hand in feedthrough order, each by its own ZOH
// recursion: the integrator k/s gives x+ = x + k Ts e, the low pass g/(s+g) gives
// x+ = a x + (1 - a) u with a = exp(-g Ts); both output their state.
TEST(Diagram, RuntimeMatchesTheBlocksSteppedOneByOne) {
  const double ts = 125e-6;
  const double k = 300.0;
  const double g = 1000.0;
  Diagram d = integrator_loop(k);
  d.block("lp", LowPass::model({g}), {"y"}, {"y_f"});
  d.output("y_f");
  DiagramRuntime rt(d, ts);
  const double a = std::exp(-g * ts);
  double x_int = 0.0;
  double x_lp = 0.0;
  const int e = rt.signal_index("e");
  ASSERT_GE(e, 0);
  for (int n = 0; n < 200; ++n) {
    const double r = n < 100 ? 1.0 : -0.5;
    double out[2];
    rt.step(std::span(&r, 1), out);
    const double y = x_int;
    const double y_f = x_lp;
    const double err = r - y;
    x_int += k * ts * err;
    x_lp = a * x_lp + (1.0 - a) * y;
    EXPECT_NEAR(out[0], y, 1e-13);
    EXPECT_NEAR(out[1], y_f, 1e-13);
    EXPECT_NEAR(rt.signal(e), err, 1e-13);
    EXPECT_EQ(rt.signal(rt.signal_index("r")), r);
  }
  EXPECT_NEAR(x_lp, -0.5, 0.1);  // settled near the second reference: the run went somewhere
  rt.reset();
  EXPECT_EQ(rt.signal(e), 0.0);
  const double r = 0.0;
  double out[2];
  rt.step(std::span(&r, 1), out);
  EXPECT_EQ(out[0], 0.0);
  EXPECT_EQ(out[1], 0.0);
}

TEST(Diagram, RuntimeMatchesDiscreteLinearModel) {
  const double ts = 125e-6;
  Diagram d = integrator_loop(300.0);
  d.block("lp", LowPass::model({1000.0}), {"y"}, {"y_f"});
  d.output("y_f");
  DiagramRuntime rt(d, ts);
  const StateSpace m = d.linear_model(ts);
  Eigen::VectorXd x = Eigen::VectorXd::Zero(m.states());
  for (int k = 0; k < 200; ++k) {
    const double r = k < 100 ? 1.0 : -0.5;
    double out[2];
    rt.step(std::span(&r, 1), out);
    const Eigen::VectorXd y = m.C * x + m.D * Eigen::VectorXd::Constant(1, r);
    x = m.A * x + m.B * Eigen::VectorXd::Constant(1, r);
    EXPECT_NEAR(out[0], y(0), 1e-13);
    EXPECT_NEAR(out[1], y(1), 1e-13);
  }
}

// A rig may leave a channel it does not measure at any value: inputs that no block reads must
// not reach the outputs, not even as 0 * NaN.
TEST(Diagram, UnreadInputCannotReachTheOutputs) {
  Diagram d = integrator_loop(100.0);
  d.input("unused");
  DiagramRuntime rt(d, 1e-3);
  const double in[2] = {1.0, std::numeric_limits<double>::quiet_NaN()};
  double y = 0.0;
  for (int k = 0; k < 3; ++k) rt.step(in, std::span(&y, 1));
  EXPECT_NEAR(y, 1.0 - 0.9 * 0.9, 1e-12);  // y[2] of x+ = x + 0.1 (1 - x)
}

TEST(Diagram, RuntimeStepDoesNotAllocate) {
  DiagramRuntime rt(integrator_loop(10.0), 1e-3);
  const double r = 1.0;
  double y = 0.0;
  test::AllocationGuard guard;
  for (int k = 0; k < 100; ++k) rt.step(std::span(&r, 1), std::span(&y, 1));
  EXPECT_EQ(guard.allocations(), 0u);
  EXPECT_GT(y, 0.0);
}

TEST(Diagram, AlgebraicLoopIsRejectedByName) {
  Diagram d;
  d.input("r");
  d.sum("a", {{1.0, "r"}, {0.5, "b"}});
  d.gain("b", 1.0, "a");
  d.output("b");
  try {
    DiagramRuntime rt(d, 1e-3);
    FAIL() << "expected an exception";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("algebraic loop"), std::string::npos) << e.what();
  }
  // The linear model can still solve it: b = r / (1 - 0.5).
  EXPECT_NEAR(d.linear_model().D(0, 0), 2.0, 1e-12);
}

TEST(Diagram, UndefinedAndDuplicateSignalsAreNamed) {
  Diagram d;
  d.input("r");
  d.gain("y", 2.0, "typo");
  d.output("y");
  try {
    d.check();
    FAIL() << "expected an exception";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("'typo'"), std::string::npos) << e.what();
  }
  EXPECT_THROW(d.gain("y", 1.0, "r"), std::invalid_argument);
}

TEST(Diagram, IncludeBindsInputsAndPrefixesInternals) {
  Diagram outer;
  outer.input("w");
  outer.include(integrator_loop(20.0), "inner.", {{"r", "w"}});
  outer.output("inner.y");
  const StateSpace sys = outer.linear_model();
  EXPECT_NEAR(sys.A(0, 0), -20.0, 1e-12);
  EXPECT_THROW(outer.include(integrator_loop(1.0), "x.", {}), std::invalid_argument);
}

}  // namespace
}  // namespace jointrig
