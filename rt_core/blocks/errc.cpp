#include "rt_core/blocks/errc.hpp"

#include "rt_core/core/check.hpp"

namespace jointrig {

void Errc::Params::validate() const {
  require_positive("errc.beta", beta);
  require_positive("errc.Kp", Kp);
  require_positive("errc.Ki", Ki);
  require_positive("errc.Rg", Rg);
}

StateSpace Errc::model(const Params& p) {
  p.validate();
  Eigen::MatrixXd a(1, 1), b(1, 4), c(1, 1), d(1, 4);
  a << 0.0;
  b << 1.0, -1.0, 0.0, 0.0;  // integral of tau_l^cmd - tau_s (Fig. 4.14)
  c << p.beta * p.Ki;
  d << 0.0, 0.0, -p.beta * p.Kp, (1.0 - p.beta) * p.Rg;  // -K_p tau_s; ERRC (1 - beta) R_g w_l
  return {a, b, c, d};
}

Errc::Errc(const Params& p, double period_s) : lti_(discretize_zoh(model(p), period_s)) {}

double Errc::step(double tau_l_cmd_Nm, double tau_s_Nm, double omega_l_hat_rad_s) noexcept {
  const double u[4] = {tau_l_cmd_Nm, tau_s_Nm, tau_s_Nm, omega_l_hat_rad_s};
  double y = 0.0;
  lti_.step(u, {&y, 1});
  return y;
}

}  // namespace jointrig
