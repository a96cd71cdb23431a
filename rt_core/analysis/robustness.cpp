#include "rt_core/analysis/robustness.hpp"

#include <cmath>
#include <limits>
#include <stdexcept>

#include "rt_core/analysis/frequency_response.hpp"
#include "rt_core/analysis/margins.hpp"

namespace jointrig::analysis {

StateSpace t_delta(const StateSpace& nominal, const StateSpace& perturbed) {
  if (nominal.inputs() != 1 || nominal.outputs() != 1 || perturbed.inputs() != 1 ||
      perturbed.outputs() != 1) {
    throw std::invalid_argument("small gain: loop transfer functions must be SISO");
  }
  if (nominal.period_s != perturbed.period_s) {
    throw std::invalid_argument("small gain: the loops must have the same period");
  }
  const StateSpace& n = nominal;
  const StateSpace& p = perturbed;
  const double d1 = 1.0 + n.D(0, 0);
  if (d1 == 0.0) throw std::invalid_argument("small gain: 1 + L_n is zero at infinity");
  // E = L - L_n (parallel).
  const Eigen::Index ne = p.states() + n.states();
  Eigen::MatrixXd ae = Eigen::MatrixXd::Zero(ne, ne), be(ne, 1), ce(1, ne);
  ae.topLeftCorner(p.states(), p.states()) = p.A;
  ae.bottomRightCorner(n.states(), n.states()) = n.A;
  be << p.B, n.B;
  ce << p.C, -n.C;
  const double de = p.D(0, 0) - n.D(0, 0);
  // S = 1 / (1 + L_n): u -> y with y = u - L_n y.
  const Eigen::MatrixXd as = n.A - n.B * n.C / d1;
  const Eigen::MatrixXd bs = n.B / d1;
  const Eigen::MatrixXd cs = -n.C / d1;
  const double ds = 1.0 / d1;
  // T Delta = S E (E first).
  const Eigen::Index ns = n.states();
  Eigen::MatrixXd a = Eigen::MatrixXd::Zero(ne + ns, ne + ns), b(ne + ns, 1), c(1, ne + ns);
  a.topLeftCorner(ne, ne) = ae;
  a.bottomLeftCorner(ns, ne) = bs * ce;
  a.bottomRightCorner(ns, ns) = as;
  b << be, bs * de;
  c << ds * ce, cs;
  return {a, b, c, Eigen::MatrixXd::Constant(1, 1, ds * de), n.period_s};
}

SmallGain small_gain(const StateSpace& nominal, const StateSpace& perturbed,
                     std::span<const double> w) {
  const StateSpace td = t_delta(nominal, perturbed);  // checks both loops
  const auto ln = FrequencyResponse(nominal).siso(w);
  const auto lp = FrequencyResponse(perturbed).siso(w);
  SmallGain r;
  r.omega_rad_s.assign(w.begin(), w.end());
  for (std::size_t i = 0; i < w.size(); ++i) {
    const std::complex<double> t = ln[i] / (1.0 + ln[i]);        // (2.64), (4.49)
    const std::complex<double> delta = (lp[i] - ln[i]) / ln[i];  // (2.63), (4.48)
    r.T_dB.push_back(20.0 * std::log10(std::abs(t)));
    r.inv_delta_dB.push_back(std::abs(delta) > 0.0 ? -20.0 * std::log10(std::abs(delta))
                                                   : std::numeric_limits<double>::infinity());
  }
  const Peak peak = peak_gain(td, w);  // (2.60), independent of the grid's density
  r.worst_ratio = peak.magnitude;
  r.worst_omega_rad_s = peak.omega_rad_s;
  r.worst_at_edge = peak.at_edge;
  r.holds = r.worst_ratio < 1.0;  // (2.61)
  return r;
}

}  // namespace jointrig::analysis
