#include "rt_core/blocks/velocity_pi.hpp"

#include "rt_core/core/check.hpp"

namespace jointrig {

void VelocityPi::Params::validate() const {
  require_positive("velocity_pi.Kps_A_s_rad", Kps_A_s_rad);
  require_positive("velocity_pi.Kis_A_rad", Kis_A_rad);
}

StateSpace VelocityPi::model(const Params& p) {
  p.validate();
  Eigen::MatrixXd a(1, 1), b(1, 2), c(1, 1), d(1, 2);
  a << 0.0;
  b << 1.0, -1.0;  // integral of omega_m^ref - omega_m
  c << p.Kis_A_rad;
  d << p.Kps_A_s_rad, -p.Kps_A_s_rad;  // (4.1): K_ps s + K_is on the error
  return {a, b, c, d};
}

Eigen::VectorXd VelocityPi::back_calculation(const Params& p) {
  p.validate();
  return Eigen::VectorXd::Constant(1, 1.0 / p.Kps_A_s_rad);  // K_is x at rate e / T_i
}

VelocityPi::VelocityPi(const Params& p, double period_s)
    : lti_(discretize_zoh(model(p), period_s)) {}

double VelocityPi::step(double omega_m_ref_rad_s, double omega_m_rad_s) noexcept {
  const double u[2] = {omega_m_ref_rad_s, omega_m_rad_s};
  double y = 0.0;
  lti_.step(u, {&y, 1});
  return y;
}

}  // namespace jointrig
