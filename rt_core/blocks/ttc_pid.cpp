#include "rt_core/blocks/ttc_pid.hpp"

#include "rt_core/core/check.hpp"

namespace jointrig {

void TtcPid::Params::validate() const {
  require_finite("ttc_pid.K_p", K_p);  // the pole placement (A.7) may make it negative
  require_positive("ttc_pid.K_i", K_i);
  require_finite("ttc_pid.K_d", K_d);
  require_positive("ttc_pid.g_pd_rad_s", g_pd_rad_s);
}

StateSpace TtcPid::model(const Params& p) {
  p.validate();
  const double g = p.g_pd_rad_s;
  Eigen::MatrixXd a(2, 2), b(2, 1), c(1, 2), d(1, 1);
  a << 0.0, 0.0,  //
      0.0, -g;
  b << 1.0, g;
  c << p.K_i, -p.K_d * g;  // K_i / s and K_d g s/(s+g) = K_d g (1 - g/(s+g))
  d << p.K_p + p.K_d * g;
  return {a, b, c, d};
}

Eigen::VectorXd TtcPid::back_calculation(const Params& p, double tracking_time_s) {
  p.validate();
  require_positive("ttc_pid.tracking_time_s", tracking_time_s);
  Eigen::VectorXd column = Eigen::VectorXd::Zero(2);
  column(0) = 1.0 / (p.K_i * tracking_time_s);  // x1 is the error integral [N m s]
  return column;
}

TtcPid::TtcPid(const Params& p, double period_s) : lti_(discretize_zoh(model(p), period_s)) {}

double TtcPid::step(double error_Nm) noexcept {
  double y = 0.0;
  lti_.step({&error_Nm, 1}, {&y, 1});
  return y;
}

}  // namespace jointrig
