#include "rt_core/blocks/integrator.hpp"

#include "rt_core/core/check.hpp"

namespace jointrig {

void Integrator::Params::validate() const {
  require_finite("integrator.gain", gain);
}

StateSpace Integrator::model(const Params& p) {
  p.validate();
  return {Eigen::MatrixXd::Zero(1, 1), Eigen::MatrixXd::Constant(1, 1, p.gain),
          Eigen::MatrixXd::Ones(1, 1), Eigen::MatrixXd::Zero(1, 1)};
}

Eigen::VectorXd Integrator::back_calculation(double command_gain, double tracking_time_s) {
  require_positive("integrator.command_gain", command_gain);
  require_positive("integrator.tracking_time_s", tracking_time_s);
  return Eigen::VectorXd::Constant(1, 1.0 / (command_gain * tracking_time_s));
}

Integrator::Integrator(const Params& p, double period_s)
    : lti_(discretize_zoh(model(p), period_s)) {}

double Integrator::step(double u) noexcept {
  double y = 0.0;
  lti_.step({&u, 1}, {&y, 1});
  return y;
}

}  // namespace jointrig
