#pragma once
// The real-time form of a linear block: a discrete state-space system with bounded dimensions,
// stored inline (Eigen fixed maximum sizes), so that output() and update() never allocate.

#include <Eigen/Dense>
#include <span>

#include "rt_core/linear/state_space.hpp"

namespace jointrig {

inline constexpr int kMaxBlockStates = 4;
inline constexpr int kMaxBlockPorts = 6;  ///< inputs or outputs of one block

/// x[k+1] = Ad x[k] + Bd u[k], y[k] = C x[k] + D u[k], with at most kMaxBlockStates states and
/// kMaxBlockPorts inputs and outputs. Built outside the tick from a discrete StateSpace.
class DiscreteLti {
 public:
  using Vector = Eigen::Matrix<double, Eigen::Dynamic, 1, 0, kMaxBlockPorts, 1>;
  using StateVector = Eigen::Matrix<double, Eigen::Dynamic, 1, 0, kMaxBlockStates, 1>;

  DiscreteLti() = default;
  /// Throws std::invalid_argument if `discrete` is continuous, invalid or too large.
  explicit DiscreteLti(const StateSpace& discrete);

  /// y = C x + D u for the present sample. u.size() == inputs(), y.size() == outputs().
  void output(std::span<const double> u, std::span<double> y) const noexcept;
  /// x <- Ad x + Bd u, with the same u as this sample's output().
  void update(std::span<const double> u) noexcept;
  /// output() then update(): one sample of a block that stands alone.
  void step(std::span<const double> u, std::span<double> y) noexcept {
    output(u, y);
    update(u);
  }
  void reset() noexcept { x_.setZero(); }

  [[nodiscard]] int states() const { return static_cast<int>(x_.size()); }
  [[nodiscard]] int inputs() const { return static_cast<int>(b_.cols()); }
  [[nodiscard]] int outputs() const { return static_cast<int>(c_.rows()); }
  /// True if output `out` depends on input `in` within the same sample (D(out, in) != 0).
  [[nodiscard]] bool feedthrough(int in) const;
  [[nodiscard]] const StateVector& state() const { return x_; }
  void set_state(const StateVector& x) noexcept { x_ = x; }

 private:
  Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, 0, kMaxBlockStates, kMaxBlockStates> a_;
  Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, 0, kMaxBlockStates, kMaxBlockPorts> b_;
  Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, 0, kMaxBlockPorts, kMaxBlockStates> c_;
  Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, 0, kMaxBlockPorts, kMaxBlockPorts> d_;
  StateVector x_;
};

}  // namespace jointrig
