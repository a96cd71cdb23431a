#include "rt_core/experiment/frf.hpp"

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <numbers>
#include <stdexcept>
#include <string>

#include "rt_core/core/fft.hpp"

namespace jointrig {

namespace {

// out = (x - its least-squares line) * w, or (x - its mean) * w when !linear.
void detrend(std::span<const double> x, const std::vector<double>& w, bool linear,
             std::vector<std::complex<double>>& out) {
  const double n = static_cast<double>(x.size());
  double sx = 0.0;
  double sxy = 0.0;
  for (std::size_t i = 0; i < x.size(); ++i) {
    sx += x[i];
    sxy += static_cast<double>(i) * x[i];
  }
  const double mi = 0.5 * (n - 1.0);
  const double slope = linear ? (sxy - mi * sx) / (n * (n * n - 1.0) / 12.0) : 0.0;
  const double intercept = sx / n - slope * mi;
  for (std::size_t i = 0; i < x.size(); ++i) {
    out[i] = (x[i] - intercept - slope * static_cast<double>(i)) * w[i];
  }
}

}  // namespace

FrequencyResponse h1_estimate(std::span<const double> x, std::span<const double> y,
                              double sample_rate_hz, std::size_t segment, SpectralWindow window) {
  if (x.size() != y.size()) throw std::invalid_argument("h1_estimate: records differ in length");
  if (segment < 8 || (segment & (segment - 1)) != 0 || segment > x.size()) {
    throw std::invalid_argument("h1_estimate: segment must be a power of two within the record");
  }
  const std::vector<double> w =
      window == SpectralWindow::hann ? hann(segment) : std::vector<double>(segment, 1.0);
  const std::size_t hop = window == SpectralWindow::hann ? segment / 2 : segment;
  const std::size_t bins = segment / 2 + 1;
  std::vector<double> sxx(bins, 0.0);
  std::vector<double> syy(bins, 0.0);
  std::vector<std::complex<double>> syx(bins, 0.0);
  std::vector<std::complex<double>> fx(segment);
  std::vector<std::complex<double>> fy(segment);
  for (std::size_t start = 0; start + segment <= x.size(); start += hop) {
    // A Hann-windowed segment loses its least-squares line (a drift would leak into every
    // bin); a rectangular one, meant to hold whole periods of a periodic excitation, only its
    // mean (removing a line would leak the periodic response's own trend).
    const bool linear = window == SpectralWindow::hann;
    detrend(x.subspan(start, segment), w, linear, fx);
    detrend(y.subspan(start, segment), w, linear, fy);
    fft(fx);
    fft(fy);
    for (std::size_t k = 0; k < bins; ++k) {
      sxx[k] += std::norm(fx[k]);
      syy[k] += std::norm(fy[k]);
      syx[k] += fy[k] * std::conj(fx[k]);
    }
  }
  FrequencyResponse r;
  for (std::size_t k = 1; k < bins; ++k) {
    if (sxx[k] <= 0.0) continue;
    r.frequency_hz.push_back(static_cast<double>(k) * sample_rate_hz /
                             static_cast<double>(segment));
    r.h.push_back(syx[k] / sxx[k]);
    r.coherence.push_back(syy[k] > 0.0 ? std::norm(syx[k]) / (sxx[k] * syy[k]) : 0.0);
  }
  return r;
}

std::size_t h1_segment(std::size_t samples, std::size_t requested) {
  std::size_t segment = requested;
  if (requested == 0) {
    segment = 1;
    while (segment * 2 <= samples / 4) segment *= 2;
    segment = std::clamp<std::size_t>(segment, 256, 16384);
  } else {
    while (segment + 1 > samples && segment > 8) segment /= 2;
  }
  if (samples < segment) {
    throw std::invalid_argument("h1_estimate: the record (" + std::to_string(samples) +
                                " samples) is shorter than a segment (" + std::to_string(segment) +
                                ")");
  }
  return segment;
}

std::size_t first_index_at(double t_s, double sample_rate_hz, std::size_t n) {
  if (!(t_s > 0.0)) return 0;
  return std::min(n, static_cast<std::size_t>(std::ceil(t_s * sample_rate_hz - 1e-9)));
}

FrequencyResponse h1_estimate(std::span<const double> x, std::span<const double> y,
                              double sample_rate_hz, const H1Spec& spec) {
  if (x.size() != y.size()) throw std::invalid_argument("h1_estimate: records differ in length");
  const std::size_t k0 = first_index_at(spec.start_s, sample_rate_hz, x.size());
  const auto xs = x.subspan(k0);
  return h1_estimate(xs, y.subspan(k0), sample_rate_hz, h1_segment(xs.size(), spec.segment),
                     spec.window);
}

FrequencyResponse dft_ratio(std::span<const double> x, std::span<const double> y,
                            double sample_rate_hz, const std::vector<double>& frequencies_hz) {
  if (x.size() != y.size()) throw std::invalid_argument("dft_ratio: records differ in length");
  FrequencyResponse r;
  for (const double f : frequencies_hz) {
    const auto dx = dft_at(x, f, sample_rate_hz);
    if (std::abs(dx) == 0.0) continue;
    r.frequency_hz.push_back(f);
    r.h.push_back(dft_at(y, f, sample_rate_hz) / dx);
    r.coherence.push_back(1.0);
  }
  return r;
}

std::complex<double> ResonanceFit::evaluate(double omega) const {
  const std::complex<double> s(0.0, omega);
  return gain * (s * s + 2.0 * zeta_z * omega_z_rad_s * s + omega_z_rad_s * omega_z_rad_s) /
         (s * s + 2.0 * zeta_p * omega_p_rad_s * s + omega_p_rad_s * omega_p_rad_s);
}

ResonanceFit fit_resonance(const FrequencyResponse& frf, double f_min_hz, double f_max_hz,
                           double min_coherence) {
  std::vector<std::size_t> use;
  for (std::size_t i = 0; i < frf.h.size(); ++i) {
    const double f = frf.frequency_hz[i];
    if (f >= f_min_hz && f <= f_max_hz && frf.coherence[i] >= min_coherence &&
        std::isfinite(std::abs(frf.h[i]))) {
      use.push_back(i);
    }
  }
  if (use.size() < 6) {
    throw std::invalid_argument("fit_resonance: only " + std::to_string(use.size()) +
                                " usable points in the band");
  }
  // Unknowns p = [a1, a0, b2, b1, b0]; per point: a1 (jw H) + a0 H - b2 (-w^2) - b1 (jw) - b0
  // = w^2 H, split into real and imaginary rows.
  const auto n = static_cast<Eigen::Index>(use.size());
  Eigen::VectorXd scale = Eigen::VectorXd::Ones(n);
  Eigen::VectorXd p = Eigen::VectorXd::Zero(5);
  for (int iteration = 0; iteration < 8; ++iteration) {
    Eigen::MatrixXd a(2 * n, 5);
    Eigen::VectorXd b(2 * n);
    for (Eigen::Index r = 0; r < n; ++r) {
      const std::size_t i = use[static_cast<std::size_t>(r)];
      const double w = 2.0 * std::numbers::pi * frf.frequency_hz[i];
      const std::complex<double> h = frf.h[i];
      const std::complex<double> jw(0.0, w);
      const double weight = std::sqrt(frf.coherence[i]) / scale(r);
      const std::complex<double> row[5] = {jw * h, h, w * w, -jw, -1.0};
      const std::complex<double> rhs = w * w * h;
      for (int c = 0; c < 5; ++c) {
        a(2 * r, c) = weight * row[c].real();
        a(2 * r + 1, c) = weight * row[c].imag();
      }
      b(2 * r) = weight * rhs.real();
      b(2 * r + 1) = weight * rhs.imag();
    }
    // Columns differ by orders of magnitude (w^2 vs 1): equilibrate before solving.
    Eigen::VectorXd col = a.colwise().norm().transpose();
    for (int c = 0; c < 5; ++c) {
      if (col(c) == 0.0) col(c) = 1.0;
    }
    const Eigen::MatrixXd as = a * col.cwiseInverse().asDiagonal();
    p = as.colPivHouseholderQr().solve(b).cwiseQuotient(col);
    for (Eigen::Index r = 0; r < n; ++r) {
      const double w = 2.0 * std::numbers::pi * frf.frequency_hz[use[static_cast<std::size_t>(r)]];
      scale(r) = std::abs(std::complex<double>(p(1) - w * w, p(0) * w));
      if (scale(r) <= 0.0) scale(r) = 1.0;
    }
  }
  const double a1 = p(0);
  const double a0 = p(1);
  const double b2 = p(2);
  const double b1 = p(3);
  const double b0 = p(4);
  if (!(a0 > 0.0) || b2 == 0.0 || !(b0 / b2 > 0.0)) {
    throw std::invalid_argument("fit_resonance: the data show no resonance and anti-resonance");
  }
  ResonanceFit fit;
  fit.gain = b2;
  fit.omega_p_rad_s = std::sqrt(a0);
  fit.zeta_p = a1 / (2.0 * fit.omega_p_rad_s);
  fit.omega_z_rad_s = std::sqrt(b0 / b2);
  fit.zeta_z = b1 / b2 / (2.0 * fit.omega_z_rad_s);
  return fit;
}

}  // namespace jointrig
