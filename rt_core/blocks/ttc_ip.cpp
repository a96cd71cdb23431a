#include "rt_core/blocks/ttc_ip.hpp"

#include "rt_core/core/check.hpp"

namespace jointrig {

void TtcIp::Params::validate() const {
  require_positive("ttc_ip.K_i1", K_i1);
  require_finite("ttc_ip.K_pt", K_pt);  // may be negative: poles below omega_r ask for it
  require_positive("ttc_ip.f_s", f_s);
}

StateSpace TtcIp::model(const Params& p) {
  p.validate();
  Eigen::MatrixXd a(1, 1), b(1, 3), c(1, 1), d(1, 3);
  a << 0.0;
  b << p.K_i1, 0.0, 0.0;  // K_i1 / s on the error
  c << 1.0;
  d << 0.0, -p.K_pt, -p.f_s;  // I-P: K_pt on tau_s, f_s on omega_s_hat
  return {a, b, c, d};
}

Eigen::VectorXd TtcIp::back_calculation(const Params& p, double tracking_time_s) {
  p.validate();
  require_positive("ttc_ip.tracking_time_s", tracking_time_s);
  return Eigen::VectorXd::Constant(1, 1.0 / tracking_time_s);  // x is the integral current [A]
}

TtcIp::TtcIp(const Params& p, double period_s) : lti_(discretize_zoh(model(p), period_s)) {}

double TtcIp::step(double error_Nm, double tau_s_Nm, double omega_s_rad_s) noexcept {
  const double u[3] = {error_Nm, tau_s_Nm, omega_s_rad_s};
  double y = 0.0;
  lti_.step(u, {&y, 1});
  return y;
}

}  // namespace jointrig
