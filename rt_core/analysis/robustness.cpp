#include "rt_core/analysis/robustness.hpp"

#include <cmath>
#include <limits>
#include <stdexcept>

#include "rt_core/analysis/frequency_response.hpp"

namespace jointrig::analysis {

SmallGain small_gain(const StateSpace& nominal, const StateSpace& perturbed,
                     std::span<const double> w) {
  if (nominal.inputs() != 1 || nominal.outputs() != 1 || perturbed.inputs() != 1 ||
      perturbed.outputs() != 1) {
    throw std::invalid_argument("small gain: loop transfer functions must be SISO");
  }
  const auto ln = FrequencyResponse(nominal).siso(w);
  const auto lp = FrequencyResponse(perturbed).siso(w);
  SmallGain r;
  r.omega_rad_s.assign(w.begin(), w.end());
  for (std::size_t i = 0; i < w.size(); ++i) {
    const std::complex<double> t = ln[i] / (1.0 + ln[i]);        // (2.64), (4.49)
    const std::complex<double> delta = (lp[i] - ln[i]) / ln[i];  // (2.63), (4.48)
    const double ratio = std::abs(t * delta);                    // (2.60)
    r.T_dB.push_back(20.0 * std::log10(std::abs(t)));
    r.inv_delta_dB.push_back(std::abs(delta) > 0.0 ? -20.0 * std::log10(std::abs(delta))
                                                   : std::numeric_limits<double>::infinity());
    if (ratio > r.worst_ratio || i == 0) {
      r.worst_ratio = ratio;
      r.worst_omega_rad_s = w[i];
    }
  }
  r.holds = r.worst_ratio < 1.0;  // (2.61)
  return r;
}

}  // namespace jointrig::analysis
