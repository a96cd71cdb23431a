#pragma once
// Linear time-invariant systems in state-space form: the one representation that every block of
// the control core describes itself in, that the tick runs (after exact zero-order-hold
// discretisation) and that the linear analysis interconnects. Not for the tick itself: it
// allocates (see lti.hpp for the real-time form).

#include <Eigen/Dense>
#include <complex>
#include <string>
#include <vector>

namespace jointrig {

/// x' = A x + B u, y = C x + D u in continuous time (period_s == 0), or
/// x[k+1] = A x[k] + B u[k], y[k] = C x[k] + D u[k] in discrete time with sample period period_s.
struct StateSpace {
  Eigen::MatrixXd A, B, C, D;
  double period_s = 0.0;  ///< 0 for continuous time, else the sample period Ts [s].

  StateSpace() = default;
  StateSpace(Eigen::MatrixXd a, Eigen::MatrixXd b, Eigen::MatrixXd c, Eigen::MatrixXd d,
             double period_s = 0.0);

  /// A static gain y = D u with no state.
  static StateSpace gain(Eigen::MatrixXd d, double period_s = 0.0);

  [[nodiscard]] int states() const { return static_cast<int>(A.rows()); }
  [[nodiscard]] int inputs() const { return static_cast<int>(B.cols()); }
  [[nodiscard]] int outputs() const { return static_cast<int>(C.rows()); }
  [[nodiscard]] bool is_discrete() const { return period_s > 0.0; }

  /// Throws std::invalid_argument naming `what` when sizes disagree or an entry is not finite.
  void validate(const std::string& what = "state space") const;

  /// Transfer matrix G at one complex frequency: s for continuous systems, z for discrete ones.
  [[nodiscard]] Eigen::MatrixXcd evaluate(std::complex<double> s_or_z) const;

  /// Frequency response at omega [rad/s]: G(j omega), or G(exp(j omega Ts)) if discrete.
  [[nodiscard]] Eigen::MatrixXcd frequency_response(double omega_rad_s) const;

  /// Eigenvalues of A: continuous poles [rad/s] or discrete poles (z-plane).
  [[nodiscard]] Eigen::VectorXcd poles() const;

  /// Continuous: all poles in the open left half plane; discrete: inside the unit circle.
  [[nodiscard]] bool is_stable() const;

  /// The subsystem from input `in` to output `out` (SISO).
  [[nodiscard]] StateSpace siso(int out, int in) const;
};

/// Exact zero-order-hold discretisation at period_s [s]: with the augmented matrix
/// M = [[A, B], [0, 0]], exp(M Ts) = [[Ad, Bd], [0, I]]; C and D are unchanged.
StateSpace discretize_zoh(const StateSpace& continuous, double period_s);

}  // namespace jointrig
