#include "rt_core/analysis/frequency_response.hpp"

#include <gtest/gtest.h>

#include <random>

namespace jointrig::analysis {
namespace {

StateSpace random_system(int n, int m, int p, double period_s, unsigned seed) {
  std::mt19937 gen(seed);
  std::normal_distribution<double> dist;
  auto rnd = [&](int r, int c) {
    Eigen::MatrixXd x(r, c);
    for (int i = 0; i < r; ++i)
      for (int j = 0; j < c; ++j) x(i, j) = dist(gen);
    return x;
  };
  return {rnd(n, n) * 50.0, rnd(n, m), rnd(p, n), rnd(p, m), period_s};
}

// The Hessenberg solve gives the same transfer matrix as a dense LU solve of (pI - A).
TEST(FrequencyResponse, MatchesDenseSolveContinuousAndDiscrete) {
  for (const double ts : {0.0, 1e-3}) {
    const StateSpace sys = random_system(10, 3, 2, ts, 7);
    const FrequencyResponse fr(sys);
    for (const double w : logspace(0.1, ts > 0.0 ? 3000.0 : 1e5, 37)) {
      const Eigen::MatrixXcd dense = sys.frequency_response(w);
      const Eigen::MatrixXcd fast = fr.at(w);
      EXPECT_LT((dense - fast).norm(), 1e-10 * (1.0 + dense.norm())) << "w = " << w;
      EXPECT_LT(std::abs(fr.siso_at(w, 1, 2) - dense(1, 2)), 1e-10 * (1.0 + dense.norm()));
    }
  }
}

TEST(FrequencyResponse, SisoOverGridMatchesPointwise) {
  const StateSpace sys = random_system(6, 2, 2, 0.0, 3);
  const FrequencyResponse fr(sys);
  const auto w = logspace(1.0, 1e4, 50);
  const auto h = fr.siso(w, 0, 1);
  ASSERT_EQ(h.size(), w.size());
  for (std::size_t i = 0; i < w.size(); ++i) {
    EXPECT_LT(std::abs(h[i] - sys.frequency_response(w[i])(0, 1)), 1e-10 * (1.0 + std::abs(h[i])));
  }
}

// A first-order lag k/(s + a) has |G(j a)| = k / (a sqrt 2) and a phase of -45 deg there.
TEST(FrequencyResponse, FirstOrderLagClosedForm) {
  Eigen::MatrixXd a(1, 1), b(1, 1), c(1, 1), d(1, 1);
  a << -200.0;
  b << 1.0;
  c << 600.0;
  d << 0.0;
  const FrequencyResponse fr(StateSpace(a, b, c, d));
  const auto h = fr.siso_at(200.0);
  EXPECT_NEAR(std::abs(h), 3.0 / std::sqrt(2.0), 1e-12);
  EXPECT_NEAR(std::arg(h), -std::numbers::pi / 4.0, 1e-12);
}

TEST(FrequencyResponse, StaticGainHasNoStates) {
  const FrequencyResponse fr(StateSpace::gain(Eigen::MatrixXd::Constant(1, 1, 2.5)));
  EXPECT_EQ(fr.siso_at(10.0), std::complex<double>(2.5, 0.0));
}

TEST(Logspace, EndpointsAndBadInputNameTheField) {
  const auto w = logspace(1.0, 1000.0, 4);
  ASSERT_EQ(w.size(), 4u);
  EXPECT_DOUBLE_EQ(w[0], 1.0);
  EXPECT_NEAR(w[1], 10.0, 1e-12);
  EXPECT_DOUBLE_EQ(w[3], 1000.0);
  auto message = [](auto f) {
    try {
      f();
    } catch (const std::invalid_argument& e) {
      return std::string(e.what());
    }
    return std::string("no exception");
  };
  EXPECT_NE(message([] { (void)logspace(0.0, 10.0, 5); }).find("w_min"), std::string::npos);
  EXPECT_NE(message([] { (void)logspace(10.0, 1.0, 5); }).find("w_max"), std::string::npos);
  EXPECT_NE(message([] { (void)logspace(10.0, 10.0, 5); }).find("w_max"), std::string::npos);
  EXPECT_NE(message([] { (void)logspace(1.0, 10.0, 1); }).find("points"), std::string::npos);
}

}  // namespace
}  // namespace jointrig::analysis
