#include "rt_core/experiment/metrics.hpp"

#include <algorithm>
#include <cmath>
#include <complex>
#include <limits>
#include <numbers>
#include <numeric>
#include <stdexcept>

#include "rt_core/core/fft.hpp"

namespace jointrig {

namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr double kTwoPi = 2.0 * std::numbers::pi;

// Growth above this rate [1/s], with an oscillation still above 0.5 % of the step, is unstable.
constexpr double kUnstableGrowth_1_s = 0.5;
constexpr double kUnstableResidual = 0.005;

double mean(std::span<const double> x) {
  if (x.empty()) return kNaN;
  return std::accumulate(x.begin(), x.end(), 0.0) / static_cast<double>(x.size());
}

double rms_about_mean(std::span<const double> x) {
  const double m = mean(x);
  double s = 0.0;
  for (const double v : x) s += (v - m) * (v - m);
  return x.empty() ? kNaN : std::sqrt(s / static_cast<double>(x.size()));
}

double max_abs(std::span<const double> x) {
  double m = 0.0;
  for (const double v : x) m = std::max(m, std::abs(v));
  return m;
}

// The frequency [rad/s] of the largest spectral peak of x with at least two cycles in the
// record: linear trend removed, no window (the oscillations analysed are transients that start
// with the record), zero padded, refined by parabolic interpolation; NaN for fewer than 16
// samples.
double dominant_frequency(std::span<const double> x, double fs) {
  if (x.size() < 16) return kNaN;
  const std::size_t n = next_pow2(4 * x.size());
  const double len = static_cast<double>(x.size());
  // Least-squares line through (i, x[i]).
  double sx = 0.0;
  double sxy = 0.0;
  for (std::size_t i = 0; i < x.size(); ++i) {
    sx += x[i];
    sxy += static_cast<double>(i) * x[i];
  }
  const double mi = 0.5 * (len - 1.0);
  const double sii = len * (len * len - 1.0) / 12.0;
  const double slope = (sxy - mi * sx) / sii;
  const double icpt = sx / len - slope * mi;
  std::vector<std::complex<double>> f(n, 0.0);
  for (std::size_t i = 0; i < x.size(); ++i) f[i] = x[i] - icpt - slope * static_cast<double>(i);
  fft(f);
  const auto first = static_cast<std::size_t>(std::ceil(2.0 * static_cast<double>(n) / len));
  if (first + 2 >= n / 2) return kNaN;
  std::size_t best = first;
  for (std::size_t k = first; k < n / 2; ++k) {
    if (std::abs(f[k]) > std::abs(f[best])) best = k;
  }
  double delta = 0.0;
  if (best > first) {
    const double a = std::abs(f[best - 1]);
    const double b = std::abs(f[best]);
    const double c = std::abs(f[best + 1]);
    const double den = a - 2.0 * b + c;
    if (den != 0.0) delta = 0.5 * (a - c) / den;
  }
  return kTwoPi * (static_cast<double>(best) + delta) * fs / static_cast<double>(n);
}

// Centred moving average over n samples (shorter at the ends).
std::vector<double> moving_average(std::span<const double> x, std::size_t n) {
  std::vector<double> out(x.size());
  if (n <= 1) {
    std::copy(x.begin(), x.end(), out.begin());
    return out;
  }
  std::vector<double> prefix(x.size() + 1, 0.0);
  for (std::size_t i = 0; i < x.size(); ++i) prefix[i + 1] = prefix[i] + x[i];
  const std::size_t half = n / 2;
  for (std::size_t i = 0; i < x.size(); ++i) {
    const std::size_t lo = i >= half ? i - half : 0;
    const std::size_t hi = std::min(x.size(), lo + n);
    out[i] = (prefix[hi] - prefix[lo]) / static_cast<double>(hi - lo);
  }
  return out;
}

}  // namespace

std::vector<double> channel_values(const Recording& rec, const std::string& name,
                                   const PlantParams& nominal) {
  if (rec.has(name)) {
    const auto c = rec.channel(name);
    return {c.begin(), c.end()};
  }
  const double ts = rec.period_s();
  if (name == "tau_ext_est_Nm" || name == "impulse_ext_Nms") {
    const auto tau = rec.channel("tau_s_Nm");
    const auto acc = rec.channel("a_l_rad_s2");
    std::vector<double> v(tau.size());
    for (std::size_t i = 0; i < v.size(); ++i) v[i] = tau[i] - nominal.Jl_kgm2 * acc[i];  // (2.65)
    if (name == "tau_ext_est_Nm") return v;
    double p = 0.0;
    for (auto& x : v) {
      const double now = x;
      x = p;
      p += now * ts;
    }
    return v;
  }
  if (name == "impulse_s_Nms") {
    const auto tau = rec.channel("tau_s_Nm");
    std::vector<double> v(tau.size());
    double p = 0.0;
    for (std::size_t i = 0; i < v.size(); ++i) {
      v[i] = p;  // P_s at t_k: the torque held over the previous periods
      p += tau[i] * ts;
    }
    return v;
  }
  throw std::invalid_argument("no channel '" + name + "'");
}

Oscillation oscillation(std::span<const double> e, double fs, std::size_t from) {
  Oscillation o;
  if (from >= e.size() || e.size() - from < 64) {
    o.growth_rate_1_s = kNaN;
    o.frequency_rad_s = kNaN;
    o.rms_first = kNaN;
    o.rms_last = kNaN;
    return o;
  }
  const auto w = e.subspan(from);
  constexpr std::size_t kParts = 8;
  const std::size_t len = w.size() / kParts;
  double st = 0.0;
  double sl = 0.0;
  double stt = 0.0;
  double stl = 0.0;
  for (std::size_t i = 0; i < kParts; ++i) {
    const double r = rms_about_mean(w.subspan(i * len, len));
    const double t = (static_cast<double>(i * len) + 0.5 * static_cast<double>(len)) / fs;
    const double l = std::log(std::max(r, 1e-300));
    st += t;
    sl += l;
    stt += t * t;
    stl += t * l;
    if (i == 0) o.rms_first = r;
    if (i + 1 == kParts) o.rms_last = r;
  }
  const double n = static_cast<double>(kParts);
  o.growth_rate_1_s = (n * stl - st * sl) / (n * stt - st * st);
  o.frequency_rad_s = dominant_frequency(w, fs);
  return o;
}

StepMetrics step_metrics(std::span<const double> y, std::span<const double> tau_s, double fs,
                         const StepSpec& spec, bool completed) {
  const double a = spec.target - spec.initial;
  if (!(std::abs(a) > 0.0) || !std::isfinite(a)) {
    throw std::invalid_argument("step: target must differ from the initial value");
  }
  StepMetrics m;
  const std::size_t k0 = first_index_at(spec.start_s, fs, y.size());
  if (k0 >= y.size()) throw std::invalid_argument("step: the step lies beyond the record");
  const std::vector<double> ys =
      moving_average(y, static_cast<std::size_t>(std::max(1.0, std::round(spec.smoothing_s * fs))));
  auto progress = [&](std::size_t k) { return (ys[k] - spec.initial) / a; };
  double t10 = kNaN;
  double t90 = kNaN;
  double peak = -std::numeric_limits<double>::infinity();
  std::size_t last_out = y.size();  // last sample outside the band
  bool finite = true;
  for (std::size_t k = k0; k < y.size(); ++k) {
    const double p = progress(k);
    if (!std::isfinite(p)) finite = false;
    const double t = static_cast<double>(k) / fs - spec.start_s;
    if (std::isnan(t10) && p >= 0.1) t10 = t;
    if (std::isnan(t90) && p >= 0.9) t90 = t;
    peak = std::max(peak, p);
    if (std::abs(p - 1.0) > spec.band) last_out = k;
  }
  m.rise_time_s = t90 - t10;
  m.overshoot_pct = std::max(0.0, peak - 1.0) * 100.0;
  if (last_out == y.size()) {
    m.settling_time_s = 0.0;
  } else if (last_out + 1 >= y.size()) {
    m.settling_time_s = kNaN;
  } else {
    m.settling_time_s = static_cast<double>(last_out + 1) / fs - spec.start_s;
  }
  const std::size_t tail = std::max<std::size_t>(1, (y.size() - k0) / 10);
  m.final_value = mean(y.subspan(y.size() - tail));
  m.steady_state_error = spec.target - m.final_value;
  m.peak_torsion_torque_Nm = max_abs(tau_s);
  std::vector<double> e(y.begin(), y.end());
  for (auto& v : e) v -= spec.target;
  m.oscillation =
      oscillation(e, fs, first_index_at(spec.start_s + spec.analysis_delay_s, fs, y.size()));
  const bool growing = m.oscillation.growth_rate_1_s > kUnstableGrowth_1_s &&
                       m.oscillation.rms_last > kUnstableResidual * std::abs(a);
  m.stable = completed && finite && !growing;
  return m;
}

BackdriveMetrics backdrive_metrics(std::span<const double> a_l, std::span<const double> tau_d,
                                   std::span<const double> tau_s, double fs,
                                   const BackdriveSpec& spec) {
  if (a_l.size() != tau_d.size() || a_l.size() < 64) {
    throw std::invalid_argument("backdrive: records too short or of different lengths");
  }
  BackdriveMetrics m;
  // G_bf = a_l / tau_l^ext, tau_l^ext = -tau_d, from the DFTs of the whole records.
  const std::size_t n = next_pow2(a_l.size());
  std::vector<std::complex<double>> x(n, 0.0);
  std::vector<std::complex<double>> y(n, 0.0);
  for (std::size_t i = 0; i < a_l.size(); ++i) {
    x[i] = -tau_d[i];
    y[i] = a_l[i];
  }
  fft(x);
  fft(y);
  const double df = fs / static_cast<double>(n);
  double x_max = 0.0;
  for (std::size_t k = 1; k < n / 2 && k * df <= spec.max_hz; ++k)
    x_max = std::max(x_max, std::abs(x[k]));
  double low_db = 0.0;
  double low_abs = 0.0;
  int low_count = 0;
  m.resonance_peak_db = -std::numeric_limits<double>::infinity();
  m.resonance_frequency_rad_s = kNaN;
  for (std::size_t k = 1; k < n / 2; ++k) {
    const double f = static_cast<double>(k) * df;
    if (f > spec.max_hz) break;
    if (std::abs(x[k]) < 1e-3 * x_max) continue;  // excitation zeros (a pulse's sinc)
    const std::complex<double> h = y[k] / x[k];
    const double db = 20.0 * std::log10(std::abs(h) * spec.Jl_nominal_kgm2);
    if (f >= spec.low_min_hz && f <= spec.low_max_hz) {
      low_db += db;
      low_abs += std::abs(h);
      ++low_count;
    } else if (f > spec.low_max_hz && db > m.resonance_peak_db) {
      m.resonance_peak_db = db;
      m.resonance_frequency_rad_s = kTwoPi * f;
    }
    m.gbf.frequency_hz.push_back(f);
    m.gbf.h.push_back(h);
    m.gbf.coherence.push_back(1.0);
  }
  m.gbf_low_db = low_count > 0 ? low_db / low_count : kNaN;
  m.gbf_low_kgm2_inv = low_count > 0 ? low_abs / low_count : kNaN;
  const double from_s = spec.excitation_end_s + spec.residual_delay_s;
  const std::size_t kr = first_index_at(from_s, fs, a_l.size());
  const std::size_t ke = spec.residual_window_s > 0.0
                             ? first_index_at(from_s + spec.residual_window_s, fs, a_l.size())
                             : a_l.size();
  if (ke > kr && ke - kr >= 64) {
    const auto w = a_l.subspan(kr, ke - kr);
    m.residual_rms_rad_s2 = rms_about_mean(w);
    m.residual_frequency_rad_s = dominant_frequency(w, fs);
  } else {
    m.residual_rms_rad_s2 = kNaN;
    m.residual_frequency_rad_s = kNaN;
  }
  const std::size_t kn = first_index_at(spec.excitation_start_s, fs, a_l.size());
  m.noise_rms_rad_s2 = kn >= 64 ? rms_about_mean(a_l.subspan(0, kn)) : kNaN;
  const double noise = std::isnan(m.noise_rms_rad_s2) ? 0.0 : m.noise_rms_rad_s2;
  m.residual_vibration_rms_rad_s2 =
      std::sqrt(std::max(0.0, m.residual_rms_rad_s2 * m.residual_rms_rad_s2 - noise * noise));
  m.impact_torque_Nm = max_abs(tau_s);
  return m;
}

FrfIdentification identify(const ResonanceFit& fit, FrfInput input, double rg) {
  FrfIdentification id;
  id.fit = fit;
  const double wz2 = fit.omega_z_rad_s * fit.omega_z_rad_s;
  const double wp2 = fit.omega_p_rad_s * fit.omega_p_rad_s;
  if (input == FrfInput::current) {
    id.Jm_kgm2 = 1.0 / fit.gain;
    id.omega_a_rad_s = fit.omega_z_rad_s;
    id.omega_r_rad_s = fit.omega_p_rad_s;
    id.Jl_kgm2 = rg * rg * id.Jm_kgm2 * (wp2 / wz2 - 1.0);
    id.Ks_Nm_rad = id.Jl_kgm2 * wz2;
  } else {
    id.Jl_kgm2 = 1.0 / fit.gain;
    id.omega_r_rad_s = fit.omega_p_rad_s;
    id.omega_a_rad_s = wp2 > wz2 ? std::sqrt(wp2 - wz2) : kNaN;
    id.Ks_Nm_rad = id.Jl_kgm2 * (wp2 - wz2);
    id.Jm_kgm2 = id.Ks_Nm_rad / (wz2 * rg * rg);
  }
  return id;
}

FrfMetrics frf_metrics(std::span<const double> x, std::span<const double> y, double fs,
                       const FrfSpec& spec) {
  if (x.size() != y.size()) throw std::invalid_argument("frf: records of different lengths");
  const std::size_t k0 = first_index_at(spec.start_s, fs, x.size());
  if (x.size() - k0 < 64) throw std::invalid_argument("frf: the record after start_s is too short");
  FrfMetrics m;
  if (spec.input == FrfInput::current) {
    // The mean motor velocity over each period, (theta_m[k] - theta_m[k-1]) / Ts, against the
    // current held over that same period: a_m / tau_m = j w (omega_m / i_q) / K_tn, without the
    // half-period offset that theta_m itself would have, and with no rigid-body ramp. The
    // segment is the one for the whole record from start_s (that of the disturbance input).
    const auto xs = x.subspan(k0);
    const auto ys = y.subspan(k0);
    std::vector<double> v(ys.size(), 0.0);
    for (std::size_t k = 1; k < ys.size(); ++k) v[k] = (ys[k] - ys[k - 1]) * fs;
    m.response = h1_estimate(xs.subspan(1), std::span<const double>(v).subspan(1), fs,
                             h1_segment(xs.size(), spec.segment), spec.window);
    for (std::size_t i = 0; i < m.response.h.size(); ++i) {
      const double w = kTwoPi * m.response.frequency_hz[i];
      m.response.h[i] *= std::complex<double>(0.0, w) / spec.nominal.Kt_Nm_A;
    }
  } else {
    m.response = h1_estimate(x, y, fs, spec.h1());
  }
  double coh = 0.0;
  int count = 0;
  for (std::size_t i = 0; i < m.response.h.size(); ++i) {
    const double f = m.response.frequency_hz[i];
    if (f >= spec.f_min_hz && f <= spec.f_max_hz) {
      coh += m.response.coherence[i];
      ++count;
    }
  }
  m.mean_coherence = count > 0 ? coh / count : kNaN;
  try {
    const ResonanceFit fit =
        fit_resonance(m.response, spec.f_min_hz, spec.f_max_hz, spec.min_coherence);
    m.id = identify(fit, spec.input, spec.nominal.Rg);
    m.identified = std::isfinite(m.id.Jl_kgm2) && m.id.Jl_kgm2 > 0.0 &&
                   std::isfinite(m.id.Ks_Nm_rad) && m.id.Ks_Nm_rad > 0.0;
    if (!m.identified) m.identification_error = "the fit gives non-physical parameters";
  } catch (const std::invalid_argument& e) {
    m.identification_error = e.what();
  }
  return m;
}

ContactMetrics contact_metrics(std::span<const double> theta_l, std::span<const double> tau_s,
                               std::span<const double> a_l, double fs, const ContactSpec& spec) {
  if (theta_l.size() != tau_s.size() || theta_l.size() != a_l.size() || theta_l.size() < 2) {
    throw std::invalid_argument("contact: records too short or of different lengths");
  }
  ContactMetrics m;
  // Load velocity from the load angle over a window long enough to average the quantisation.
  const std::size_t lag = std::max<std::size_t>(1, static_cast<std::size_t>(0.01 * fs));
  std::vector<double> v(theta_l.size(), 0.0);
  for (std::size_t k = lag; k < v.size(); ++k) {
    v[k] = (theta_l[k] - theta_l[k - lag]) * fs / static_cast<double>(lag);
  }
  bool in = false;
  std::size_t first = theta_l.size();
  for (std::size_t k = 0; k < theta_l.size(); ++k) {
    const double d = theta_l[k] - spec.theta_c_rad;
    if (!in && d > 0.0) {
      in = true;
      ++m.contacts;
      if (first == theta_l.size()) first = k;
    } else if (in && d < -spec.hysteresis_rad) {
      in = false;
    }
  }
  m.bounces = std::max(0, m.contacts - 1);
  m.final_distance_rad = spec.theta_c_rad - theta_l.back();
  const std::size_t tail = std::max<std::size_t>(1, v.size() / 20);
  m.final_velocity_rad_s = mean(std::span<const double>(v).subspan(v.size() - tail));
  if (first == theta_l.size()) {
    m.first_contact_s = kNaN;
    m.approach_velocity_rad_s = kNaN;
    m.impact_torque_Nm = kNaN;
    m.impact_external_torque_Nm = kNaN;
    m.time_to_rest_s = kNaN;
    m.rebound_velocity_rad_s = kNaN;
    m.restitution = kNaN;
    m.at_rest = std::abs(m.final_velocity_rad_s) < spec.rest_velocity_rad_s;
    return m;
  }
  m.first_contact_s = static_cast<double>(first) / fs;
  m.approach_velocity_rad_s = v[first];
  std::size_t last_moving = v.size();
  for (std::size_t k = first; k < theta_l.size(); ++k) {
    m.impact_torque_Nm = std::max(m.impact_torque_Nm, std::abs(tau_s[k]));
    m.impact_external_torque_Nm =
        std::max(m.impact_external_torque_Nm, std::abs(tau_s[k] - spec.Jl_nominal_kgm2 * a_l[k]));
    if (std::abs(v[k]) > spec.rest_velocity_rad_s) last_moving = k;
    m.rebound_velocity_rad_s = std::max(m.rebound_velocity_rad_s, -v[k]);
  }
  m.restitution =
      m.approach_velocity_rad_s > 0.0 ? m.rebound_velocity_rad_s / m.approach_velocity_rad_s : kNaN;
  if (last_moving == v.size()) {
    m.time_to_rest_s = 0.0;
    m.at_rest = true;
  } else if (last_moving + 1 >= v.size()) {
    m.time_to_rest_s = kNaN;
    m.at_rest = false;
  } else {
    m.time_to_rest_s = static_cast<double>(last_moving + 1 - first) / fs;
    m.at_rest = true;
  }
  return m;
}

}  // namespace jointrig
