#include "rt_core/blocks/rrc.hpp"

#include "rt_core/core/check.hpp"

namespace jointrig {

void Rrc::Params::validate() const {
  require_positive("rrc.alpha", alpha);
  require_positive("rrc.Kt_Nm_A", Kt_Nm_A);
  require_positive("rrc.Rg", Rg);
}

StateSpace Rrc::model(const Params& p) {
  p.validate();
  Eigen::MatrixXd d(1, 2);
  d << p.alpha, (1.0 - p.alpha) / (p.Rg * p.Kt_Nm_A);  // (2.32): J'_m = J_m / alpha
  return StateSpace::gain(d);
}

Rrc::Rrc(const Params& p) {
  const StateSpace m = model(p);
  k_cmd_ = m.D(0, 0);
  k_tau_ = m.D(0, 1);
}

double Rrc::step(double iq_tilde_A, double tau_s_Nm) const noexcept {
  return k_cmd_ * iq_tilde_A + k_tau_ * tau_s_Nm;
}

}  // namespace jointrig
