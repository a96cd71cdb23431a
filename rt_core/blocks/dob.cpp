#include "rt_core/blocks/dob.hpp"

#include "rt_core/core/check.hpp"

namespace jointrig {

void Dob::Params::validate() const {
  require_positive("dob.g_dm_rad_s", g_dm_rad_s);
  require_positive("dob.Kt_Nm_A", Kt_Nm_A);
  require_positive("dob.Jm_kgm2", Jm_kgm2);
}

StateSpace Dob::model(const Params& p) {
  p.validate();
  const double g = p.g_dm_rad_s;
  Eigen::MatrixXd a(1, 1), b(1, 2), c(1, 1), d(1, 2);
  a << -g;                                // (2.3): the g/(s+g) filter
  b << g * p.Kt_Nm_A, g * g * p.Jm_kgm2;  // of K_tn i_q + J_mn g_dm omega_m
  c << 1.0;
  d << 0.0, -g * p.Jm_kgm2;  // minus J_mn g_dm omega_m
  return {a, b, c, d};
}

Dob::Dob(const Params& p, double period_s) : lti_(discretize_zoh(model(p), period_s)) {}

double Dob::step(double iq_A, double omega_m_rad_s) noexcept {
  const double u[2] = {iq_A, omega_m_rad_s};
  double y = 0.0;
  lti_.step(u, {&y, 1});
  return y;
}

}  // namespace jointrig
