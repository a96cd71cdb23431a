#include "rt_core/core/fft.hpp"

#include <cmath>
#include <numbers>
#include <stdexcept>

namespace jointrig {

std::size_t next_pow2(std::size_t n) {
  std::size_t p = 1;
  while (p < n) p <<= 1;
  return p;
}

void fft(std::vector<std::complex<double>>& x) {
  const std::size_t n = x.size();
  if (n == 0 || (n & (n - 1)) != 0) {
    throw std::invalid_argument("fft: size " + std::to_string(n) + " is not a power of two");
  }
  // Bit-reversal permutation.
  for (std::size_t i = 1, j = 0; i < n; ++i) {
    std::size_t bit = n >> 1;
    for (; (j & bit) != 0; bit >>= 1) j ^= bit;
    j ^= bit;
    if (i < j) std::swap(x[i], x[j]);
  }
  // Butterflies; twiddles computed directly per stage (accurate for long transforms).
  for (std::size_t len = 2; len <= n; len <<= 1) {
    const double angle = -2.0 * std::numbers::pi / static_cast<double>(len);
    for (std::size_t k = 0; k < len / 2; ++k) {
      const std::complex<double> w = std::polar(1.0, angle * static_cast<double>(k));
      for (std::size_t i = k; i < n; i += len) {
        const std::complex<double> u = x[i];
        const std::complex<double> v = x[i + len / 2] * w;
        x[i] = u + v;
        x[i + len / 2] = u - v;
      }
    }
  }
}

std::complex<double> dft_at(std::span<const double> x, double frequency_hz, double sample_rate_hz) {
  // A rotating phasor, re-anchored exactly every 1024 samples to bound the rounding drift.
  const double step = -2.0 * std::numbers::pi * frequency_hz / sample_rate_hz;
  const std::complex<double> rot = std::polar(1.0, step);
  std::complex<double> acc = 0.0;
  std::complex<double> w = 1.0;
  for (std::size_t i = 0; i < x.size(); ++i) {
    if (i % 1024 == 0) w = std::polar(1.0, step * static_cast<double>(i));
    acc += x[i] * w;
    w *= rot;
  }
  return acc;
}

std::vector<double> hann(std::size_t n) {
  std::vector<double> w(n);
  for (std::size_t i = 0; i < n; ++i) {
    w[i] =
        0.5 *
        (1.0 - std::cos(2.0 * std::numbers::pi * static_cast<double>(i) / static_cast<double>(n)));
  }
  return w;
}

}  // namespace jointrig
