#include "rt_core/loop/oscillation_detector.hpp"

#include <cmath>
#include <stdexcept>

#include "rt_core/core/check.hpp"

namespace jointrig {

void OscillationDetector::Params::validate() const {
  require_positive("instability.period_s", period_s);
  require_positive("instability.hysteresis", hysteresis);
  require_positive("instability.baseline_cutoff_rad_s", baseline_cutoff_rad_s);
  require_positive("instability.max_half_cycle_s", max_half_cycle_s);
  if (!std::isfinite(growth_ratio) || growth_ratio <= 1.0) {
    throw std::invalid_argument("instability.growth_ratio must be above 1 (got " +
                                std::to_string(growth_ratio) + ")");
  }
  if (growing_half_cycles < 1) {
    throw std::invalid_argument("instability.growing_half_cycles must be at least 1");
  }
}

OscillationDetector::OscillationDetector(const Params& params) : params_(params) {
  params_.validate();
  alpha_ = 1.0 - std::exp(-params_.baseline_cutoff_rad_s * params_.period_s);
  max_half_ticks_ =
      static_cast<std::uint32_t>(std::ceil(params_.max_half_cycle_s / params_.period_s));
}

void OscillationDetector::reset() noexcept {
  started_ = false;
  baseline_ = 0.0;
  sign_ = 0;
  peak_ = 0.0;
  age_ = 0;
  last_peak_[0] = last_peak_[1] = 0.0;
  growing_ = 0;
  unstable_ = false;
  trip_peak_ = 0.0;
}

void OscillationDetector::finish_half_cycle(int sign, double peak) noexcept {
  double& previous = last_peak_[sign > 0 ? 0 : 1];
  if (previous > 0.0 && peak >= params_.growth_ratio * previous) {
    ++growing_;
  } else {
    growing_ = 0;
  }
  previous = peak;
  if (growing_ >= params_.growing_half_cycles && !unstable_) {
    unstable_ = true;
    trip_peak_ = peak;
  }
}

bool OscillationDetector::step(double x) noexcept {
  if (!params_.enabled || unstable_) return unstable_;
  if (!started_) {
    started_ = true;
    baseline_ = x;
  }
  baseline_ += alpha_ * (x - baseline_);
  const double d = x - baseline_;
  const double h = params_.hysteresis;
  const double magnitude = std::abs(d);

  if (sign_ == 0) {
    if (magnitude > h) {
      sign_ = d > 0.0 ? 1 : -1;
      peak_ = magnitude;
      age_ = 0;
    }
    return false;
  }
  const bool crossed = sign_ > 0 ? d < -h : d > h;
  if (crossed) {
    finish_half_cycle(sign_, peak_);
    sign_ = -sign_;
    peak_ = magnitude;
    age_ = 0;
    return unstable_;
  }
  if ((sign_ > 0 ? d : -d) > peak_) peak_ = magnitude;
  if (++age_ > max_half_ticks_) {
    // Too slow to be an oscillation: forget the history, wait for a fresh half-cycle.
    sign_ = 0;
    growing_ = 0;
    last_peak_[0] = last_peak_[1] = 0.0;
  }
  return false;
}

}  // namespace jointrig
