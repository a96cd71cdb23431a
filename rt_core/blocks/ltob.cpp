#include "rt_core/blocks/ltob.hpp"

#include "rt_core/core/check.hpp"

namespace jointrig {

void Ltob::Params::validate() const {
  require_positive("ltob.g_dl_rad_s", g_dl_rad_s);
  require_positive("ltob.Ks_Nm_rad", Ks_Nm_rad);
  require_positive("ltob.Jl_kgm2", Jl_kgm2);
  require_positive("ltob.Rg", Rg);
}

void load_side_observer_matrices(double g, double ks, double jl, double rg, Eigen::MatrixXd& a,
                                 Eigen::MatrixXd& b) {
  // Elementary symmetric functions of l1 = l2 = l3 = g.
  const double l_sum = 3.0 * g;        // l1 + l2 + l3
  const double l_pairs = 3.0 * g * g;  // l1 l2 + l2 l3 + l3 l1
  const double l_prod = g * g * g;     // l1 l2 l3
  a.resize(3, 3);
  a << -l_sum, -ks, 0.0,             // (2.23)
      l_pairs / ks, 0.0, -1.0 / jl,  //
      -jl * l_prod / ks, 0.0, 0.0;
  b.resize(3, 2);
  b << ks / rg, l_sum,               // (2.24)
      0.0, 1.0 / jl - l_pairs / ks,  //
      0.0, jl * l_prod / ks;
}

StateSpace Ltob::model(const Params& p) {
  p.validate();
  Eigen::MatrixXd a, b;
  load_side_observer_matrices(p.g_dl_rad_s, p.Ks_Nm_rad, p.Jl_kgm2, p.Rg, a, b);
  Eigen::MatrixXd c(1, 3);
  c << 0.0, 0.0, 1.0;  // (2.25)
  return {a, b, c, Eigen::MatrixXd::Zero(1, 2)};
}

Ltob::Ltob(const Params& p, double period_s) : lti_(discretize_zoh(model(p), period_s)) {}

double Ltob::step(double omega_m_rad_s, double tau_s_Nm) noexcept {
  const double u[2] = {omega_m_rad_s, tau_s_Nm};
  double y = 0.0;
  lti_.step(u, {&y, 1});
  return y;
}

}  // namespace jointrig
