#include "rt_core/linear/state_space.hpp"

#include <gtest/gtest.h>

#include <cmath>

namespace jointrig {
namespace {

TEST(StateSpace, ZohOfFirstOrderLagIsExact) {
  const double g = 628.0;
  const double ts = 125e-6;
  const StateSpace c(Eigen::MatrixXd::Constant(1, 1, -g), Eigen::MatrixXd::Constant(1, 1, g),
                     Eigen::MatrixXd::Ones(1, 1), Eigen::MatrixXd::Zero(1, 1));
  const StateSpace d = discretize_zoh(c, ts);
  EXPECT_NEAR(d.A(0, 0), std::exp(-g * ts), 1e-15);
  EXPECT_NEAR(d.B(0, 0), 1.0 - std::exp(-g * ts), 1e-15);
  EXPECT_DOUBLE_EQ(d.period_s, ts);
}

TEST(StateSpace, ZohOfDoubleIntegratorMatchesClosedForm) {
  Eigen::MatrixXd a(2, 2), b(2, 1);
  a << 0, 1, 0, 0;
  b << 0, 1;
  const StateSpace d = discretize_zoh(
      StateSpace(a, b, Eigen::MatrixXd::Identity(2, 2), Eigen::MatrixXd::Zero(2, 1)), 0.01);
  EXPECT_NEAR(d.A(0, 1), 0.01, 1e-15);
  EXPECT_NEAR(d.B(0, 0), 0.5 * 0.01 * 0.01, 1e-15);
  EXPECT_NEAR(d.B(1, 0), 0.01, 1e-15);
}

TEST(StateSpace, FrequencyResponseOfLag) {
  const double g = 100.0;
  const StateSpace c(Eigen::MatrixXd::Constant(1, 1, -g), Eigen::MatrixXd::Constant(1, 1, g),
                     Eigen::MatrixXd::Ones(1, 1), Eigen::MatrixXd::Zero(1, 1));
  const auto h = c.frequency_response(g)(0, 0);
  EXPECT_NEAR(std::abs(h), 1.0 / std::sqrt(2.0), 1e-12);
  EXPECT_NEAR(std::arg(h), -M_PI / 4, 1e-12);
  EXPECT_TRUE(c.is_stable());
}

TEST(StateSpace, ValidateNamesTheMismatch) {
  const StateSpace bad(Eigen::MatrixXd::Zero(2, 2), Eigen::MatrixXd::Zero(1, 1),
                       Eigen::MatrixXd::Zero(1, 2), Eigen::MatrixXd::Zero(1, 1));
  try {
    bad.validate("plant");
    FAIL() << "expected an exception";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("plant: B has 1 rows"), std::string::npos) << e.what();
  }
  EXPECT_THROW((void)discretize_zoh(StateSpace::gain(Eigen::MatrixXd::Ones(1, 1)), -1.0),
               std::invalid_argument);
}

}  // namespace
}  // namespace jointrig
