#include "rt_core/blocks/force_impulse.hpp"

#include "rt_core/core/check.hpp"

namespace jointrig {

void ForceImpulse::Params::validate() const {
  require_positive("force_impulse.beta", beta);
  require_positive("force_impulse.Kv", Kv);
  require_positive("force_impulse.Kp", Kp);
  require_positive("force_impulse.Rg", Rg);
}

StateSpace ForceImpulse::model(const Params& p) {
  p.validate();
  Eigen::MatrixXd d(1, 4);
  d << p.beta * p.Kp, -p.beta * p.Kp, -p.beta * p.Kv,  // Fig. 5.2: K_p (P^cmd - P_s) - K_v tau_s
      (1.0 - p.beta) * p.Rg;                           // ERRC, Fig. 4.1
  return StateSpace::gain(d);
}

ForceImpulse::ForceImpulse(const Params& p, double period_s)
    : lti_(discretize_zoh(model(p), period_s)) {}

double ForceImpulse::step(double P_cmd_Nms, double P_s_Nms, double tau_s_Nm,
                          double omega_l_hat_rad_s) noexcept {
  const double u[4] = {P_cmd_Nms, P_s_Nms, tau_s_Nm, omega_l_hat_rad_s};
  double y = 0.0;
  lti_.step(u, {&y, 1});
  return y;
}

}  // namespace jointrig
