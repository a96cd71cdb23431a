#include "rt_core/loop/signals.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <stdexcept>

#include "rt_core/core/check.hpp"
#include "rt_core/core/fft.hpp"

namespace jointrig {

namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr double kTwoPi = 2.0 * std::numbers::pi;
constexpr double kMaxHarmonic = 65536.0;  // of 1/period_s, for multisine_schroeder

}  // namespace

Signal Signal::constant(double value) {
  require_finite("signal.value", value);
  Signal s;
  s.offset_ = value;
  s.peak_abs_ = std::abs(value);
  return s;
}

Signal Signal::step(double amplitude, double start_s, double offset) {
  require_finite("signal.amplitude", amplitude);
  require_finite("signal.start_s", start_s);
  require_finite("signal.offset", offset);
  Signal s;
  s.kind_ = Kind::step;
  s.a_ = amplitude;
  s.start_s_ = start_s;
  s.offset_ = offset;
  s.peak_abs_ = std::max(std::abs(offset), std::abs(offset + amplitude));
  s.end_s_ = start_s;
  return s;
}

Signal Signal::pulse(double amplitude, double start_s, double width_s, double offset) {
  Signal s = step(amplitude, start_s, offset);
  require_positive("signal.width_s", width_s);
  s.kind_ = Kind::pulse;
  s.b_ = width_s;
  s.end_s_ = start_s + width_s;
  return s;
}

Signal Signal::square(double high, double low, double period_s, double duty, double start_s,
                      double offset) {
  require_finite("signal.high", high);
  require_finite("signal.low", low);
  require_positive("signal.period_s", period_s);
  if (!(duty > 0.0 && duty < 1.0)) throw std::invalid_argument("signal.duty must be in (0, 1)");
  require_finite("signal.start_s", start_s);
  require_finite("signal.offset", offset);
  Signal s;
  s.kind_ = Kind::square;
  s.a_ = high;
  s.b_ = low;
  s.c_ = period_s;
  s.d_ = duty;
  s.start_s_ = start_s;
  s.offset_ = offset;
  s.peak_abs_ = std::max({std::abs(offset), std::abs(offset + high), std::abs(offset + low)});
  s.end_s_ = kInf;
  return s;
}

Signal Signal::ramp(double slope_per_s, double start_s, double duration_s, double offset) {
  require_finite("signal.slope_per_s", slope_per_s);
  require_finite("signal.start_s", start_s);
  require_non_negative("signal.duration_s", duration_s);
  require_finite("signal.offset", offset);
  Signal s;
  s.kind_ = Kind::ramp;
  s.a_ = slope_per_s;
  s.b_ = duration_s;
  s.start_s_ = start_s;
  s.offset_ = offset;
  const bool endless = duration_s == 0.0 && slope_per_s != 0.0;
  s.peak_abs_ =
      endless ? kInf : std::max(std::abs(offset), std::abs(offset + slope_per_s * duration_s));
  s.end_s_ = endless ? kInf : start_s + duration_s;
  return s;
}

Signal Signal::chirp(double amplitude, double f0_hz, double f1_hz, double start_s,
                     double duration_s, bool logarithmic, double offset) {
  require_finite("signal.amplitude", amplitude);
  if (logarithmic) {
    require_positive("signal.f0_hz", f0_hz);
  } else {
    require_non_negative("signal.f0_hz", f0_hz);
  }
  require_positive("signal.f1_hz", f1_hz);
  require_finite("signal.start_s", start_s);
  require_positive("signal.duration_s", duration_s);
  require_finite("signal.offset", offset);
  if (logarithmic && f0_hz == f1_hz) {
    throw std::invalid_argument("signal.f1_hz must differ from f0_hz for a logarithmic sweep");
  }
  Signal s;
  s.kind_ = Kind::chirp;
  s.a_ = amplitude;
  s.b_ = duration_s;
  s.c_ = f0_hz;
  s.d_ = f1_hz;
  s.logarithmic_ = logarithmic;
  s.start_s_ = start_s;
  s.offset_ = offset;
  s.peak_abs_ = std::abs(offset) + std::abs(amplitude);
  s.end_s_ = start_s + duration_s;
  return s;
}

Signal Signal::multisine(std::vector<Tone> tones, double start_s, double duration_s,
                         double offset) {
  if (tones.empty()) throw std::invalid_argument("signal.tones must not be empty");
  double bound = std::abs(offset);
  for (const auto& t : tones) {
    require_positive("signal.tones.frequency_hz", t.frequency_hz);
    require_finite("signal.tones.amplitude", t.amplitude);
    require_finite("signal.tones.phase_rad", t.phase_rad);
    bound += std::abs(t.amplitude);
  }
  require_finite("signal.start_s", start_s);
  require_non_negative("signal.duration_s", duration_s);
  require_finite("signal.offset", offset);
  Signal s;
  s.kind_ = Kind::multisine;
  s.tones_ = std::move(tones);
  s.b_ = duration_s;
  s.start_s_ = start_s;
  s.offset_ = offset;
  s.peak_abs_ = bound;
  s.end_s_ = duration_s > 0.0 ? start_s + duration_s : kInf;
  return s;
}

Signal Signal::multisine_schroeder(double peak, double f_min_hz, double f_max_hz, double period_s,
                                   double start_s, double duration_s, double offset) {
  require_positive("signal.amplitude", peak);
  require_positive("signal.period_s", period_s);
  require_positive("signal.f_min_hz", f_min_hz);
  require_positive("signal.f_max_hz", f_max_hz);
  if (f_max_hz < f_min_hz) throw std::invalid_argument("signal.f_max_hz must be >= f_min_hz");
  // Bounds the harmonic indices (before they are cast to integers) and the peak measurement.
  if (f_max_hz * period_s > kMaxHarmonic) {
    throw std::invalid_argument("signal.f_max_hz: f_max_hz * period_s must not exceed 65536");
  }
  const double df = 1.0 / period_s;
  const auto k0 = static_cast<long>(std::ceil(f_min_hz / df - 1e-9));
  const auto k1 = static_cast<long>(std::floor(f_max_hz / df + 1e-9));
  if (k1 < k0 || k1 < 1) {
    throw std::invalid_argument(
        "signal.period_s: no harmonic of 1/period_s in [f_min_hz, f_max_hz]");
  }
  const auto n = static_cast<double>(k1 - std::max(k0, 1L) + 1);
  if (n > 5000) throw std::invalid_argument("signal.period_s: more than 5000 tones");
  std::vector<Tone> tones;
  for (long k = std::max(k0, 1L); k <= k1; ++k) {
    const auto i = static_cast<double>(tones.size() + 1);
    tones.push_back({static_cast<double>(k) * df, 1.0, -std::numbers::pi * i * (i - 1.0) / n});
  }
  // Scale to the requested peak, measured over one period at >= 16 samples per fastest cycle.
  // The samples x_i = sum_k sin(2 pi k i / N + phi_k) = -Im(FFT(e^{-j phi_k})_i), in
  // O(N log N) rather than O(N K).
  const std::size_t samples =
      next_pow2(static_cast<std::size_t>(std::ceil(16.0 * f_max_hz * period_s)));
  std::vector<std::complex<double>> spectrum(samples);
  for (std::size_t j = 0; j < tones.size(); ++j) {
    spectrum[static_cast<std::size_t>(std::max(k0, 1L)) + j] = std::polar(1.0, -tones[j].phase_rad);
  }
  fft(spectrum);
  double max_abs = 0.0;
  for (const auto& x : spectrum) max_abs = std::max(max_abs, std::abs(x.imag()));
  for (auto& t : tones) t.amplitude = peak / max_abs;
  Signal s = multisine(std::move(tones), start_s, duration_s, offset);
  s.period_s_ = period_s;
  s.peak_abs_ = std::abs(offset) + peak * 1.01;  // the sampled peak; between samples a little more
  return s;
}

Signal Signal::tabulated(double sample_period_s) const {
  Signal s = *this;
  for (auto& c : s.children_) c = c.tabulated(sample_period_s);
  if (kind_ != Kind::multisine || !(period_s_ > 0.0) || !(sample_period_s > 0.0)) return s;
  const double samples = period_s_ / sample_period_s;
  const double n = std::nearbyint(samples);
  if (n < 1.0 || n > 1e6 || std::abs(samples - n) > 1e-9 * n) return s;
  auto table = std::make_shared<std::vector<double>>(static_cast<std::size_t>(n));
  for (std::size_t k = 0; k < table->size(); ++k) {
    const double tau = static_cast<double>(k) * sample_period_s;
    double y = 0.0;
    for (const auto& tone : tones_) {
      y += tone.amplitude * std::sin(kTwoPi * tone.frequency_hz * tau + tone.phase_rad);
    }
    (*table)[k] = y;
  }
  s.table_ = std::move(table);
  s.table_step_s_ = sample_period_s;
  return s;
}

Signal Signal::sequence(std::vector<std::pair<double, Signal>> segments) {
  if (segments.empty()) throw std::invalid_argument("signal.segments must not be empty");
  Signal s;
  s.kind_ = Kind::sequence;
  double t = 0.0;
  for (std::size_t i = 0; i < segments.size(); ++i) {
    const double d = segments[i].first;
    if (i + 1 < segments.size()) {
      require_positive("signal.segments.duration_s", d);
    } else {
      require_non_negative("signal.segments.duration_s", d);
    }
    s.child_start_s_.push_back(t);
    s.peak_abs_ = std::max(s.peak_abs_, segments[i].second.peak_abs());
    s.children_.push_back(std::move(segments[i].second));
    t += d;
  }
  s.start_s_ = s.children_.front().start_s();
  s.end_s_ = s.child_start_s_.back() + s.children_.back().end_s();
  return s;
}

Signal Signal::sum(std::vector<Signal> terms) {
  if (terms.empty()) throw std::invalid_argument("signal.terms must not be empty");
  Signal s;
  s.kind_ = Kind::sum;
  s.start_s_ = kInf;
  s.end_s_ = -kInf;
  for (const auto& t : terms) {
    s.peak_abs_ += t.peak_abs();
    s.start_s_ = std::min(s.start_s_, t.start_s());
    s.end_s_ = std::max(s.end_s_, t.end_s());
  }
  s.children_ = std::move(terms);
  return s;
}

double Signal::operator()(double t) const noexcept {
  return offset_ + shape(t);
}

double Signal::shape(double t) const noexcept {
  const double tau = t - start_s_;
  switch (kind_) {
    case Kind::constant:
      return 0.0;
    case Kind::step:
      return tau >= 0.0 ? a_ : 0.0;
    case Kind::pulse:
      return tau >= 0.0 && tau < b_ ? a_ : 0.0;
    case Kind::square: {
      if (tau < 0.0) return 0.0;
      const double phase = tau / c_ - std::floor(tau / c_);
      return phase < d_ ? a_ : b_;
    }
    case Kind::ramp:
      if (tau < 0.0) return 0.0;
      return a_ * (b_ > 0.0 ? std::min(tau, b_) : tau);
    case Kind::chirp: {
      if (tau < 0.0 || tau >= b_) return 0.0;
      double phi = 0.0;
      if (logarithmic_) {
        const double k = d_ / c_;
        phi = kTwoPi * c_ * b_ / std::log(k) * (std::pow(k, tau / b_) - 1.0);
      } else {
        phi = kTwoPi * (c_ * tau + (d_ - c_) * tau * tau / (2.0 * b_));
      }
      return a_ * std::sin(phi);
    }
    case Kind::multisine: {
      if (tau < 0.0 || (b_ > 0.0 && tau >= b_)) return 0.0;
      if (table_) {
        const double x = tau / table_step_s_;
        const double k = std::nearbyint(x);
        if (std::abs(x - k) < 1e-6) {
          const auto n = table_->size();
          return (*table_)[static_cast<std::size_t>(k) % n];
        }
      }
      double y = 0.0;
      for (const auto& tone : tones_) {
        y += tone.amplitude * std::sin(kTwoPi * tone.frequency_hz * tau + tone.phase_rad);
      }
      return y;
    }
    case Kind::sequence: {
      std::size_t i = 0;
      while (i + 1 < children_.size() && t >= child_start_s_[i + 1]) ++i;
      return children_[i](t - child_start_s_[i]);
    }
    case Kind::sum: {
      double y = 0.0;
      for (const auto& c : children_) y += c(t);
      return y;
    }
  }
  return 0.0;
}

}  // namespace jointrig
