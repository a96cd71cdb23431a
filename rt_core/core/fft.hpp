#pragma once
// Spectral tools for the experiment metrics (never used in the tick): an in-place radix-2
// Cooley-Tukey FFT and the DFT of a real sequence at arbitrary frequencies.
//
//   X[k] = sum_{n=0}^{N-1} x[n] exp(-j 2 pi k n / N)                  fft(), N a power of two
//   X(f) = sum_{n=0}^{N-1} x[n] exp(-j 2 pi f n / f_s)                dft_at()

#include <complex>
#include <span>
#include <vector>

namespace jointrig {

/// In-place forward FFT; throws std::invalid_argument unless x.size() is a power of two.
void fft(std::vector<std::complex<double>>& x);

/// The smallest power of two >= n (n >= 1).
std::size_t next_pow2(std::size_t n);

/// DFT of x at frequency_hz for samples taken at sample_rate_hz.
std::complex<double> dft_at(std::span<const double> x, double frequency_hz, double sample_rate_hz);

/// Hann window w[n] = 0.5 (1 - cos(2 pi n / N)) (periodic form).
std::vector<double> hann(std::size_t n);

}  // namespace jointrig
