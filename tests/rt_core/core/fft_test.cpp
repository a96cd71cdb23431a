#include "rt_core/core/fft.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

namespace jointrig {
namespace {

std::complex<double> naive_dft(const std::vector<std::complex<double>>& x, std::size_t k) {
  std::complex<double> s = 0.0;
  const double n = static_cast<double>(x.size());
  for (std::size_t i = 0; i < x.size(); ++i) {
    s += x[i] * std::polar(1.0, -2.0 * std::numbers::pi * static_cast<double>(k * i) / n);
  }
  return s;
}

TEST(Fft, MatchesTheNaiveDft) {
  std::vector<std::complex<double>> x(64);
  for (std::size_t i = 0; i < x.size(); ++i) {
    x[i] = {std::sin(0.3 * static_cast<double>(i)) + 0.1 * static_cast<double>(i % 7),
            std::cos(1.7 * static_cast<double>(i))};
  }
  auto y = x;
  fft(y);
  for (std::size_t k = 0; k < x.size(); ++k) {
    EXPECT_NEAR(std::abs(y[k] - naive_dft(x, k)), 0.0, 1e-10) << k;
  }
}

TEST(Fft, PureToneFallsIntoItsBinAndParsevalHolds) {
  const std::size_t n = 1024;
  std::vector<std::complex<double>> x(n);
  double energy = 0.0;
  for (std::size_t i = 0; i < n; ++i) {
    x[i] = 2.0 * std::cos(2.0 * std::numbers::pi * 37.0 * static_cast<double>(i) / n);
    energy += std::norm(x[i]);
  }
  fft(x);
  EXPECT_NEAR(std::abs(x[37]), 2.0 * n / 2.0, 1e-9);
  EXPECT_NEAR(std::abs(x[n - 37]), 2.0 * n / 2.0, 1e-9);
  double spectral = 0.0;
  for (const auto& v : x) spectral += std::norm(v);
  EXPECT_NEAR(spectral / n, energy, 1e-9 * energy);
}

TEST(Fft, RejectsSizesThatAreNotPowersOfTwo) {
  std::vector<std::complex<double>> x(12);
  EXPECT_THROW(fft(x), std::invalid_argument);
  EXPECT_EQ(next_pow2(1000), 1024u);
  EXPECT_EQ(next_pow2(1024), 1024u);
}

TEST(DftAt, EqualsTheFftBinAndHandlesLongRecords) {
  const std::size_t n = 1 << 17;
  std::vector<double> x(n);
  std::vector<std::complex<double>> c(n);
  for (std::size_t i = 0; i < n; ++i) {
    x[i] = std::sin(0.001 * static_cast<double>(i) * static_cast<double>(i % 13)) +
           std::cos(2.0 * std::numbers::pi * 5000.0 * static_cast<double>(i) / n + 0.3);
    c[i] = x[i];
  }
  fft(c);
  for (const std::size_t k : {0u, 1u, 5000u, 40000u}) {
    const auto d = dft_at(x, static_cast<double>(k), static_cast<double>(n));
    EXPECT_NEAR(std::abs(d - c[k]), 0.0, 1e-7 * (1.0 + std::abs(c[k]))) << k;
  }
}

}  // namespace
}  // namespace jointrig
