#pragma once
// First-order load-side velocity observer (LVOB), Figs. 4.10 and 4.12: estimates the load-side
// velocity omega_l from the motor-side velocity omega_m and the torsion torque tau_s, using only
// the kinematics of the torsion spring (no load inertia, no environment model):
//
//   tau_s' = K_s (omega_m / R_g - omega_l)           (the spring, Fig. 4.4)
//
// with the load acceleration a_l modelled as constant. Observer, e = tau_s - tau_s_hat:
//
//   tau_s_hat' = K_sn (omega_m / R_g - omega_l_hat) + k1 e
//   omega_l_hat' = a_l_hat + k2 e
//   a_l_hat'     = k3 e
//
// Its error dynamics have the characteristic polynomial s^3 + k1 s^2 - k2 K_sn s - k3 K_sn; for
// the true plant, omega_l_hat / omega_l = (-k2 K_sn s - k3 K_sn) / (s^3 + k1 s^2 - k2 K_sn s -
// k3 K_sn), i.e. velocity ramps are tracked without error.
//
// The dissertation does not print Fig. 4.10. This observer is inferred from the open loop
// (4.25)-(4.46), in which k1, k2 and k3 enter exactly as above (k1 in d_9, -k2 K_s in d_8,
// -k3 K_s in d_7): the loop built with it reproduces every d_i and n_i of (4.26)-(4.42) for
// arbitrary k1, k2, k3 (two misprints in (4.29) aside). The bandwidth g_wl of Table 4.3 sets a
// triple root at -g_wl, k1 = 3 g_wl, k2 = -3 g_wl^2 / K_sn, k3 = -g_wl^3 / K_sn
// (design_lvob() in design_errc.hpp): with it and zeta = 1 the loop reproduces the gain and phase
// margins of Table 4.2. Details and the verification: rt_core/LVOB.md.
//
// Inputs [omega_m [rad/s], tau_s [N m]], output omega_l_hat [rad/s]; no feedthrough.

#include "rt_core/linear/lti.hpp"
#include "rt_core/linear/state_space.hpp"

namespace jointrig {

class Lvob {
 public:
  struct Params {
    double k1_rad_s = 0.0;   ///< k1 [1/s]
    double k2 = 0.0;         ///< k2 [rad / (s^2 N m)], negative for a stable observer
    double k3 = 0.0;         ///< k3 [rad / (s^3 N m)], negative for a stable observer
    double Ks_Nm_rad = 0.0;  ///< K_sn, nominal torsion stiffness [N m / rad]
    double Rg = 0.0;         ///< R_g, gear ratio [-]
    /// Throws std::invalid_argument naming the field; requires stable error dynamics (Routh).
    void validate() const;
  };

  /// States [tau_s_hat, omega_l_hat, a_l_hat], inputs [omega_m, tau_s], output omega_l_hat.
  static StateSpace model(const Params& p);

  Lvob(const Params& p, double period_s);
  /// Estimated load-side velocity omega_l_hat [rad/s] at this sample.
  double step(double omega_m_rad_s, double tau_s_Nm) noexcept;
  void reset() noexcept { lti_.reset(); }

 private:
  DiscreteLti lti_;
};

}  // namespace jointrig
