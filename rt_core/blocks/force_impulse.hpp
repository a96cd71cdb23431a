#pragma once
// Force impulse controller on the ERRC, Figs. 5.2-5.3, (5.1)-(5.4): the I-P torque controller of
// errc.hpp transformed by separating its integrator. With the force impulses P = tau / s,
//   K_i / s (tau^cmd - tau_s) - K_p tau_s = K_i (P^cmd - P_s) - K_p s P_s,
// so the force impulse controller is a proportional gain on the impulse error and a differential
// gain (acting on tau_s = s P_s) in the feedback:
//
//   omega_m^ref_tilde = K_p (P^cmd - P_s) - K_v tau_s                       (Fig. 5.2)
//   omega_m^ref = beta omega_m^ref_tilde + (1 - beta) R_g omega_l_hat        (ERRC, Fig. 4.1)
//
// With omega_m = omega_m^ref and omega_l_hat = omega_l, P_s / P^cmd = N(s) / D(s) with
//   N(s) = (s^2 + omega_ae^2) beta K_s / R_g K_p                                         (5.2)
//   D(s) = s^4 + c K_v s^3 + (omega_re^2 + c K_p) s^2 + c K_v omega_ae^2 s + c K_p omega_ae^2,
//   (5.3) c = beta K_s / R_g. Gains: design_force_impulse() in design_errc.hpp, (5.5)-(5.7).
// Note the renaming against Table 4.3: the force impulse K_p plays the part of the ERRC's K_i, and
// K_v that of the ERRC's K_p (same values, 80.54 and 2.493, in Table 5.1).
//
// No state (P_s = tau_s / s is integrated by the controller diagram, where it is the signal
// "P_s_Nms"). Inputs [P^cmd [N m s], P_s [N m s], tau_s [N m], omega_l_hat [rad/s]], output
// omega_m^ref [rad/s].

#include "rt_core/linear/lti.hpp"
#include "rt_core/linear/state_space.hpp"

namespace jointrig {

class ForceImpulse {
 public:
  struct Params {
    double beta = 0.0;  ///< beta, equivalent resonance ratio gain [-]            (5.5)
    double Kv = 0.0;    ///< K_v, force impulse differential gain [(rad/s) / (N m)]   (5.7)
    double Kp = 0.0;    ///< K_p, force impulse proportional gain [(rad/s) / (N m s)] (5.6)
    double Rg = 0.0;    ///< R_g, gear ratio [-]
    void validate() const;
  };

  static StateSpace model(const Params& p);

  ForceImpulse(const Params& p, double period_s);
  /// Motor velocity reference omega_m^ref [rad/s] for this sample.
  double step(double P_cmd_Nms, double P_s_Nms, double tau_s_Nm, double omega_l_hat_rad_s) noexcept;

 private:
  DiscreteLti lti_;
};

}  // namespace jointrig
