#pragma once
// I-P torsion torque controller with velocity-deviation feedback, Section 3.2.3, Fig. 3.4
// ("I-P + omega_s feedback type TTC" of Fig. A.3):
//
//   i_q' = K_i1 / s (tau_s^ref - tau_s) - K_pt tau_s - f_s omega_s_hat
//
// The figure itself is not legible in the source; the law is the one that gives the printed
// closed loop. On the plant normalised by the MNC, J_m s omega_m = K_t i_q' - tau_s / R_g,
// J_l s omega_l = tau_s - tau_l^ext, s tau_s = K_s omega_s, with omega_s = omega_m / R_g - omega_l,
// eliminating omega_m and omega_l gives
//
//   s^2 tau_s = K_s K_t / (J_m R_g) i_q' - (K_s / (J_m R_g^2) + K_s / J_l) tau_s + K_s / J_l
//   tau_l^ext
//
// and with the law above (and omega_s_hat = omega_s = s tau_s / K_s) multiplied by s:
//
//   (s^3 + d_2 s^2 + d_1 s + d_0) tau_s = n_0 tau_s^ref + s omega_a^2 tau_l^ext    (3.12), (3.13)
//   n_0 = d_0 = K_s K_t K_i1 / (J_m R_g)                                          (3.14), (3.17)
//   d_2 = K_t f_s / (J_m R_g)                                                     (3.15)
//   d_1 = K_s K_t K_pt / (J_m R_g) + K_s / J_l + K_s / (J_m R_g^2)                (3.16)
//
// Only the integral acts on the error (I-P): the proportional term acts on the measured tau_s,
// so the command response (3.12) has no zeros. The error tau_s^ref - tau_s is an input, so that
// the controller diagram forms it from its own feedback signal (see the loop_feedback convention
// in rt_core/controllers/controllers.hpp).
//
// State space (one state, the integral part of the current):
//   x' = K_i1 e,   y = x - K_pt tau_s - f_s omega_s_hat.
// Inputs [e = tau_s^ref - tau_s [N m], tau_s [N m], omega_s_hat [rad/s]], output i_q' [A].

#include "rt_core/linear/lti.hpp"
#include "rt_core/linear/state_space.hpp"

namespace jointrig {

class TtcIp {
 public:
  struct Params {
    double K_i1 = 0.0;  ///< K_i1, torque integral gain [A / (N m s)] ("K_it" in Table 3.2)
    double K_pt = 0.0;  ///< K_pt, torque proportional gain on tau_s [A / (N m)]
    double f_s = 0.0;   ///< f_s, velocity deviation feedback gain [A s / rad]
    void validate() const;
  };

  static StateSpace model(const Params& p);
  /// Back-calculation anti-windup (Diagram::back_calculation; see
  /// rt_core/controllers/controller.hpp): while the controller's command is limited by e =
  /// i_applied - i_commanded [A],
  ///   x' = K_i1 (tau_s^ref - tau_s) + e / T_t,
  /// the integral current x tracking the applied current with the time constant
  /// `tracking_time_s` (ttc_mnc uses 1 / g_ts, the time constant of the placed poles). An I-P
  /// controller has no integral time K_pt / K_i1 to use instead (K_pt may be negative). Back-
  /// calculation rather than conditional integration: linear in e, so it joins the controller's
  /// one precomputed saturation column.
  static Eigen::VectorXd back_calculation(const Params& p, double tracking_time_s);

  TtcIp(const Params& p, double period_s);
  /// Current reference i_q' [A] of this sample.
  double step(double error_Nm, double tau_s_Nm, double omega_s_rad_s) noexcept;
  void reset() noexcept { lti_.reset(); }

 private:
  DiscreteLti lti_;
};

}  // namespace jointrig
