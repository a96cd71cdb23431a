#include "rt_core/blocks/mnc.hpp"

#include "rt_core/blocks/dob.hpp"
#include "rt_core/core/check.hpp"

namespace jointrig {

void Mnc::Params::validate() const {
  require_positive("mnc.g_dm_rad_s", g_dm_rad_s);
  require_positive("mnc.Kt_Nm_A", Kt_Nm_A);
  require_positive("mnc.Jm_kgm2", Jm_kgm2);
  require_positive("mnc.Rg", Rg);
}

StateSpace Mnc::model(const Params& p) {
  p.validate();
  // (3.1) is (2.3) with -tau_s / R_g added inside the filter.
  const StateSpace dob = Dob::model({p.g_dm_rad_s, p.Kt_Nm_A, p.Jm_kgm2});
  Eigen::MatrixXd b(1, 3), d(1, 3);
  b << dob.B, -p.g_dm_rad_s / p.Rg;  // (3.1)
  d << dob.D, 0.0;
  return {dob.A, b, dob.C, d};
}

Mnc::Mnc(const Params& p, double period_s) : lti_(discretize_zoh(model(p), period_s)) {}

double Mnc::step(double iq_A, double omega_m_rad_s, double tau_s_Nm) noexcept {
  const double u[3] = {iq_A, omega_m_rad_s, tau_s_Nm};
  double y = 0.0;
  lti_.step(u, {&y, 1});
  return y;
}

}  // namespace jointrig
