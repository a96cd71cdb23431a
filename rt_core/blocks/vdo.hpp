#pragma once
// Velocity deviation observer (VDO), Section 3.2.2, (3.4)-(3.11): the observer of the LTOB
// ((3.8), (3.9) are (2.23), (2.24); see ltob.hpp) with a different output, the velocity deviation
// omega_s = omega_m / R_g - omega_l (the twist rate of the torsion spring, tau_s' = K_s omega_s):
//
//   y_dl = C_dl x_l_hat + D_dl u_dl = omega_m / R_g - omega_l_hat = omega_s_hat    (3.5), (3.7)
//   C_dl = [0, -1, 0]                                                              (3.10)
//   D_dl = [1/R_g, 0]                                                              (3.11)
//
// Note the feedthrough D_dl from omega_m: the LTOB has none. On a plant that matches the nominal
// model the estimate is biased only by the external torque,
//
//   omega_s_hat = omega_s - s / J_ln (s + 3 g_dl) / (s + g_dl)^3 tau_l^ext,          (A.4)
//
// so that with tau_l^ext = 0 it equals omega_s exactly (what (3.12) assumes).
// Inputs [omega_m [rad/s], tau_s [N m]], output omega_s_hat [rad/s].

#include "rt_core/linear/lti.hpp"
#include "rt_core/linear/state_space.hpp"

namespace jointrig {

class Vdo {
 public:
  struct Params {
    double g_dl_rad_s = 0.0;  ///< g_dl = l1 = l2 = l3, observer bandwidth [rad/s]
    double Ks_Nm_rad = 0.0;   ///< K_sn, nominal torsion stiffness [N m / rad]
    double Jl_kgm2 = 0.0;     ///< J_ln, nominal load-side inertia [kg m^2]
    double Rg = 0.0;          ///< R_g, gear ratio [-]
    void validate() const;
  };

  static StateSpace model(const Params& p);

  Vdo(const Params& p, double period_s);
  /// Estimated velocity deviation omega_s_hat [rad/s] of this sample.
  double step(double omega_m_rad_s, double tau_s_Nm) noexcept;
  void reset() noexcept { lti_.reset(); }

 private:
  DiscreteLti lti_;
};

}  // namespace jointrig
