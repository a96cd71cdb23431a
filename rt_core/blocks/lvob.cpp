#include "rt_core/blocks/lvob.hpp"

#include <stdexcept>

#include "rt_core/core/check.hpp"

namespace jointrig {

void Lvob::Params::validate() const {
  require_positive("lvob.k1_rad_s", k1_rad_s);
  require_finite("lvob.k2", k2);
  require_finite("lvob.k3", k3);
  require_positive("lvob.Ks_Nm_rad", Ks_Nm_rad);
  require_positive("lvob.Rg", Rg);
  // Routh for s^3 + k1 s^2 - k2 Ks s - k3 Ks: every coefficient positive and k1 (-k2 Ks) > -k3 Ks.
  if (!(k2 < 0.0)) throw std::invalid_argument("lvob.k2 must be negative (stable observer)");
  if (!(k3 < 0.0)) throw std::invalid_argument("lvob.k3 must be negative (stable observer)");
  if (!(k1_rad_s * -k2 > -k3)) {
    throw std::invalid_argument("lvob.k3: k1 (-k2) must exceed -k3 (stable observer)");
  }
}

StateSpace Lvob::model(const Params& p) {
  p.validate();
  const double ks = p.Ks_Nm_rad;
  Eigen::MatrixXd a(3, 3), b(3, 2), c(1, 3), d(1, 2);
  a << -p.k1_rad_s, -ks, 0.0,  // tau_s_hat' = Ks (omega_m/Rg - omega_l_hat) + k1 e
      -p.k2, 0.0, 1.0,         // omega_l_hat' = a_l_hat + k2 e
      -p.k3, 0.0, 0.0;         // a_l_hat' = k3 e
  b << ks / p.Rg, p.k1_rad_s,  //
      0.0, p.k2,               //
      0.0, p.k3;
  c << 0.0, 1.0, 0.0;
  d << 0.0, 0.0;
  return {a, b, c, d};
}

Lvob::Lvob(const Params& p, double period_s) : lti_(discretize_zoh(model(p), period_s)) {}

double Lvob::step(double omega_m_rad_s, double tau_s_Nm) noexcept {
  const double u[2] = {omega_m_rad_s, tau_s_Nm};
  double y = 0.0;
  lti_.step(u, {&y, 1});
  return y;
}

}  // namespace jointrig
