#pragma once
// Frequency-response estimation and a parametric fit, for the frf and backdrive experiments.
//
// H1 estimate (Welch): the records, from start_s on, are cut into segments of length L (a power
// of two, chosen by h1_segment below), either
// Hann-windowed with 50 % overlap after removing each segment's least-squares line, or (for
// periodic excitations whose period divides L) rectangular, without overlap, after removing the
// mean; each is transformed and with S_xx = <|X|^2>, S_yy = <|Y|^2>, S_yx = <Y X*> averaged over
// segments,
//   H1(f) = S_yx / S_xx,   coherence gamma^2(f) = |S_yx|^2 / (S_xx S_yy).
//
// Resonance fit: the response H(s) = K (s^2 + b1' s + b0') / (s^2 + a1 s + a0), i.e. zeros
// omega_z, zeta_z and poles omega_p, zeta_p, by Levy's linearised least squares
//   H (s^2 + a1 s + a0) = b2 s^2 + b1 s + b0   at s = j omega_k,
// refined by Sanathanan-Koerner iterations (each equation divided by |A_prev(j omega_k)|), the
// equations weighted by coherence.

#include <complex>
#include <span>
#include <vector>

namespace jointrig {

struct FrequencyResponse {
  std::vector<double> frequency_hz;
  std::vector<std::complex<double>> h;
  std::vector<double> coherence;  ///< 1 where not estimated (single record)
};

enum class SpectralWindow { hann, rectangular };

/// H1 estimate of y/x from records sampled at sample_rate_hz. Throws std::invalid_argument for
/// mismatched records, a segment that is not a power of two or longer than the records.
FrequencyResponse h1_estimate(std::span<const double> x, std::span<const double> y,
                              double sample_rate_hz, std::size_t segment, SpectralWindow window);

/// How an H1 estimate cuts its records: the one rule of the metrics (frf_metrics) and of the
/// API's measured response (GET /experiments/{id}/frf).
struct H1Spec {
  double start_s = 0.0;     ///< the records are used from here (after the start transient)
  std::size_t segment = 0;  ///< the L asked for; 0: chosen from the record's length
  SpectralWindow window = SpectralWindow::hann;
};

/// The segment length L used for a record of `samples` samples (those from start_s on):
///   requested > 0: the requested L, halved while L >= samples (but not below 8), so that a
///                  rectangular window's L still holds whole periods of the excitation;
///   requested 0:   the largest power of two <= samples / 4 (seven half-overlapping Hann
///                  segments), within [256, 16384].
/// Throws std::invalid_argument if the record is shorter than that L.
std::size_t h1_segment(std::size_t samples, std::size_t requested);

/// The H1 estimate of y/x from the samples at and after spec.start_s (the first index
/// ceil(start_s fs)), in segments of h1_segment(those samples, spec.segment). Throws
/// std::invalid_argument as h1_segment and h1_estimate above do.
FrequencyResponse h1_estimate(std::span<const double> x, std::span<const double> y,
                              double sample_rate_hz, const H1Spec& spec);

/// The first sample at or after t_s (0 for t_s <= 0 or NaN, n beyond the record).
std::size_t first_index_at(double t_s, double sample_rate_hz, std::size_t n);

/// The ratio of the DFTs of y and x over the whole record at the given frequencies.
FrequencyResponse dft_ratio(std::span<const double> x, std::span<const double> y,
                            double sample_rate_hz, const std::vector<double>& frequencies_hz);

struct ResonanceFit {
  double gain = 0.0;  ///< K, the high-frequency gain
  double omega_z_rad_s = 0.0;
  double zeta_z = 0.0;
  double omega_p_rad_s = 0.0;
  double zeta_p = 0.0;
  /// K omega_z^2 / omega_p^2, the low-frequency gain.
  [[nodiscard]] double dc_gain() const {
    return gain * omega_z_rad_s * omega_z_rad_s / (omega_p_rad_s * omega_p_rad_s);
  }
  [[nodiscard]] std::complex<double> evaluate(double omega_rad_s) const;
};

/// Fits the model above to the points of `frf` with frequency in [f_min_hz, f_max_hz] and
/// coherence >= min_coherence. Throws std::invalid_argument if fewer than 6 points remain or
/// the fit has no real resonance.
ResonanceFit fit_resonance(const FrequencyResponse& frf, double f_min_hz, double f_max_hz,
                           double min_coherence);

}  // namespace jointrig
