#include "rt_core/integrator.hpp"

#include "rt_core/check.hpp"

namespace jointrig {

void Integrator::Params::validate() const {
  require_finite("integrator.gain", gain);
}

StateSpace Integrator::model(const Params& p) {
  p.validate();
  return {Eigen::MatrixXd::Zero(1, 1), Eigen::MatrixXd::Constant(1, 1, p.gain),
          Eigen::MatrixXd::Ones(1, 1), Eigen::MatrixXd::Zero(1, 1)};
}

Integrator::Integrator(const Params& p, double period_s)
    : lti_(discretize_zoh(model(p), period_s)) {}

double Integrator::step(double u) noexcept {
  double y = 0.0;
  lti_.step({&u, 1}, {&y, 1});
  return y;
}

}  // namespace jointrig
