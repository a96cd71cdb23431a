#include "rt_core/blocks/fpido.hpp"

#include "rt_core/blocks/low_pass.hpp"
#include "rt_core/core/check.hpp"
#include "rt_core/linear/diagram.hpp"

namespace jointrig {

void Fpido::Params::validate() const {
  require_positive("fpido.g_dm_rad_s", g_dm_rad_s);
  require_positive("fpido.Kt_Nm_A", Kt_Nm_A);
  require_positive("fpido.Jm_kgm2", Jm_kgm2);
  require_positive("fpido.Rg", Rg);
  require_non_negative("fpido.g_trq_rad_s", g_trq_rad_s);
}

StateSpace Fpido::model(const Params& p) {
  p.validate();
  const double g = p.g_dm_rad_s;
  Eigen::MatrixXd a(1, 1), b(1, 3), c(1, 1), d(1, 3);
  a << -g;  // Fig. 4.6: DOB low-pass of K_tn i_q - J_mn s omega_m - tau_s / R_g
  b << g * p.Kt_Nm_A, g * g * p.Jm_kgm2, -g / p.Rg;
  c << 1.0;
  d << 0.0, -g * p.Jm_kgm2, 1.0 / p.Rg;  // plus the measured reaction tau_s / R_g
  return {a, b, c, d};
}

StateSpace Fpido::residual_model(const Params& p) {
  p.validate();
  // Fig. 4.7 as a diagram: u = tau_oth + (1 - L_trq) tau_s / R_g, residual = u - g/(s+g) u.
  Diagram d;
  d.input("tau_oth").input("tau_s");
  std::vector<std::pair<double, std::string>> u = {{1.0, "tau_oth"}, {1.0 / p.Rg, "tau_s"}};
  if (p.g_trq_rad_s > 0.0) {
    d.block("L_trq", LowPass::model({p.g_trq_rad_s}), {"tau_s"}, {"tau_s_meas"});
    u.emplace_back(-1.0 / p.Rg, "tau_s_meas");
  } else {
    u.emplace_back(-1.0 / p.Rg, "tau_s");  // ideal sensor: L_trq = 1
  }
  d.sum("u", u);
  d.block("dob", LowPass::model({p.g_dm_rad_s}), {"u"}, {"u_hat"});
  d.sum("residual", {{1.0, "u"}, {-1.0, "u_hat"}});
  d.output("residual");
  return d.linear_model();
}

Fpido::Fpido(const Params& p, double period_s) : lti_(discretize_zoh(model(p), period_s)) {}

double Fpido::step(double iq_ref_A, double omega_m_rad_s, double tau_s_Nm) noexcept {
  const double u[3] = {iq_ref_A, omega_m_rad_s, tau_s_Nm};
  double y = 0.0;
  lti_.step(u, {&y, 1});
  return y;
}

}  // namespace jointrig
