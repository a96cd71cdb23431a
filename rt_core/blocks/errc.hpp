#pragma once
// Load-side torque control by an I-P torsion torque controller on the equivalent RRC (ERRC),
// Figs. 4.1, 4.10, 4.13 and 4.14. Its output is the motor-side velocity reference:
//
//   omega_m^ref_tilde = K_i / s (tau_l^cmd - tau_s) - K_p tau_s          (I-P, Fig. 4.14)
//   omega_m^ref = beta omega_m^ref_tilde + (1 - beta) R_g omega_l_hat      (ERRC, Fig. 4.1)
//
// With an ideal velocity loop (omega_m = omega_m^ref) and omega_l_hat = omega_l, the ERRC turns
// the spring K_s into K_s' = beta K_s (4.6): tau_s / omega_m^ref_tilde = K_s beta / R_g
// (s^2 + omega_ae^2) / (s (s^2 + (omega_re^ERRC)^2)) (4.4)-(4.5), and the loop closed by the I-P
// controller has the characteristic polynomial (4.7)-(4.8)
//   s^4 + c K_p s^3 + ((omega_re^ERRC)^2 + c K_i) s^2 + c K_p omega_ae^2 s + c K_i omega_ae^2,
//   c = K_s beta / R_g.
// Gains: design_errc() in design_errc.hpp, (4.9)-(4.15).
//
// The integral path and the proportional path read the torsion torque through separate inputs so
// that a controller can feed the integral path from its own "loop_feedback" signal (the point at
// which the linear analysis cuts the loop to obtain the open loop (4.25)).
// State x = integral of the torque error [N m s]. Inputs [tau_l^cmd [N m], tau_s for the integral
// path [N m], tau_s for the proportional path [N m], omega_l_hat [rad/s]], output
// omega_m^ref [rad/s].

#include "rt_core/linear/lti.hpp"
#include "rt_core/linear/state_space.hpp"

namespace jointrig {

class Errc {
 public:
  struct Params {
    double beta = 0.0;  ///< beta, resonance ratio gain [-]                      (4.9), (4.13)
    double Kp = 0.0;    ///< K_p, torque proportional gain [(rad/s) / (N m)]     (4.11), (4.15)
    double Ki = 0.0;    ///< K_i, torque integral gain [(rad/s) / (N m s)]       (4.10), (4.14)
    double Rg = 0.0;    ///< R_g, gear ratio [-]
    void validate() const;
  };

  static StateSpace model(const Params& p);

  Errc(const Params& p, double period_s);
  /// Motor velocity reference omega_m^ref [rad/s] for this sample; both torque paths read tau_s.
  double step(double tau_l_cmd_Nm, double tau_s_Nm, double omega_l_hat_rad_s) noexcept;
  void reset() noexcept { lti_.reset(); }

 private:
  DiscreteLti lti_;
};

}  // namespace jointrig
