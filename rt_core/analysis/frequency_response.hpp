#pragma once
// Frequency response of a StateSpace over many frequencies. A is reduced once to upper
// Hessenberg form, A = Q H Q^T (Eigen::HessenbergDecomposition, O(n^3)); then for each
// frequency G = C Q (p I - H)^-1 Q^T B + D is solved in O(n^2) per input column, since
// (p I - H) stays upper Hessenberg: one sub-diagonal to eliminate, with partial pivoting between
// neighbouring rows. p = j omega for continuous systems, p = exp(j omega Ts) for discrete ones.

#include <complex>
#include <span>
#include <vector>

#include "rt_core/linear/state_space.hpp"

namespace jointrig::analysis {

class FrequencyResponse {
 public:
  explicit FrequencyResponse(const StateSpace& sys);

  /// G(p) at one complex point p (s for continuous, z for discrete systems).
  [[nodiscard]] Eigen::MatrixXcd at_point(std::complex<double> p) const;
  /// G at omega [rad/s]: G(j omega), or G(exp(j omega Ts)) if discrete.
  [[nodiscard]] Eigen::MatrixXcd at(double omega_rad_s) const;
  /// One entry G(out, in) at omega [rad/s].
  [[nodiscard]] std::complex<double> siso_at(double omega_rad_s, int out = 0, int in = 0) const;
  /// G(out, in) at every omega [rad/s].
  [[nodiscard]] std::vector<std::complex<double>> siso(std::span<const double> omegas_rad_s,
                                                       int out = 0, int in = 0) const;

  [[nodiscard]] bool is_discrete() const { return period_s_ > 0.0; }
  [[nodiscard]] double period_s() const { return period_s_; }

 private:
  [[nodiscard]] std::complex<double> point(double omega_rad_s) const;
  /// Solves (p I - H) x = rhs in place (rhs becomes x); work holds p I - H and is overwritten.
  void solve(std::complex<double> p, Eigen::MatrixXcd& work, Eigen::VectorXcd& rhs) const;

  Eigen::MatrixXd H_;  // Q^T A Q, upper Hessenberg
  Eigen::MatrixXd B_;  // Q^T B
  Eigen::MatrixXd C_;  // C Q
  Eigen::MatrixXd D_;
  double period_s_ = 0.0;
};

/// points frequencies from w_min to w_max [rad/s], equally spaced in log; throws
/// std::invalid_argument naming w_min, w_max or points.
std::vector<double> logspace(double w_min, double w_max, int points);

/// 20 log10 |h| [dB] of each point.
std::vector<double> magnitude_db(std::span<const std::complex<double>> h);
/// arg h [deg] of each point, unwrapped along the sequence (no jump of more than 180 deg).
std::vector<double> unwrapped_phase_deg(std::span<const std::complex<double>> h);

}  // namespace jointrig::analysis
