#include "rt_core/blocks/vdo.hpp"

#include "rt_core/blocks/ltob.hpp"
#include "rt_core/core/check.hpp"

namespace jointrig {

void Vdo::Params::validate() const {
  require_positive("vdo.g_dl_rad_s", g_dl_rad_s);
  require_positive("vdo.Ks_Nm_rad", Ks_Nm_rad);
  require_positive("vdo.Jl_kgm2", Jl_kgm2);
  require_positive("vdo.Rg", Rg);
}

StateSpace Vdo::model(const Params& p) {
  p.validate();
  Eigen::MatrixXd a, b;
  load_side_observer_matrices(p.g_dl_rad_s, p.Ks_Nm_rad, p.Jl_kgm2, p.Rg, a, b);  // (3.8), (3.9)
  Eigen::MatrixXd c(1, 3), d(1, 2);
  c << 0.0, -1.0, 0.0;   // (3.10)
  d << 1.0 / p.Rg, 0.0;  // (3.11)
  return {a, b, c, d};
}

Vdo::Vdo(const Params& p, double period_s) : lti_(discretize_zoh(model(p), period_s)) {}

double Vdo::step(double omega_m_rad_s, double tau_s_Nm) noexcept {
  const double u[2] = {omega_m_rad_s, tau_s_Nm};
  double y = 0.0;
  lti_.step(u, {&y, 1});
  return y;
}

}  // namespace jointrig
