#include "rt_core/blocks/low_pass.hpp"

#include "rt_core/core/check.hpp"

namespace jointrig {

void LowPass::Params::validate() const {
  require_positive("low_pass.bandwidth_rad_s", bandwidth_rad_s);
}

StateSpace LowPass::model(const Params& p) {
  p.validate();
  const double g = p.bandwidth_rad_s;
  return {Eigen::MatrixXd::Constant(1, 1, -g), Eigen::MatrixXd::Constant(1, 1, g),
          Eigen::MatrixXd::Ones(1, 1), Eigen::MatrixXd::Zero(1, 1)};
}

LowPass::LowPass(const Params& p, double period_s) : lti_(discretize_zoh(model(p), period_s)) {}

double LowPass::step(double u) noexcept {
  double y = 0.0;
  lti_.step({&u, 1}, {&y, 1});
  return y;
}

}  // namespace jointrig
