#include "rt_core/linear/lti.hpp"

#include <stdexcept>
#include <string>

namespace jointrig {

DiscreteLti::DiscreteLti(const StateSpace& s) {
  s.validate("DiscreteLti");
  if (!s.is_discrete()) throw std::invalid_argument("DiscreteLti: system is continuous");
  if (s.states() > kMaxBlockStates || s.inputs() > kMaxBlockPorts || s.outputs() > kMaxBlockPorts) {
    throw std::invalid_argument(
        "DiscreteLti: " + std::to_string(s.states()) + " states, " + std::to_string(s.inputs()) +
        " inputs, " + std::to_string(s.outputs()) + " outputs exceed the limits " +
        std::to_string(kMaxBlockStates) + "/" + std::to_string(kMaxBlockPorts));
  }
  a_ = s.A;
  b_ = s.B;
  c_ = s.C;
  d_ = s.D;
  x_ = StateVector::Zero(s.states());
}

void DiscreteLti::output(std::span<const double> u, std::span<double> y) const noexcept {
  const Eigen::Map<const Eigen::VectorXd> um(u.data(), inputs());
  Eigen::Map<Eigen::VectorXd> ym(y.data(), outputs());
  ym.noalias() = c_ * x_;
  ym.noalias() += d_ * um;
}

void DiscreteLti::update(std::span<const double> u) noexcept {
  const Eigen::Map<const Eigen::VectorXd> um(u.data(), inputs());
  StateVector next(x_.size());
  next.noalias() = a_ * x_;
  next.noalias() += b_ * um;
  x_ = next;
}

bool DiscreteLti::feedthrough(int in) const {
  return (d_.col(in).array() != 0.0).any();
}

}  // namespace jointrig
