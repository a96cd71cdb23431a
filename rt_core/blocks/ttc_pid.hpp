#pragma once
// PID-type torsion torque controller with a pseudo differentiator, Appendix A.2, Fig. A.2:
//
//   i_q' = (K_p + K_i / s + K_d g_pd s / (s + g_pd)) (tau_s^ref - tau_s)
//        = [(K_d g_pd + K_p) s^2 + (K_p g_pd + K_i) s + K_i g_pd] / (s (s + g_pd)) e
//
// On the plant normalised by the MNC, tau_s / i_q' = c / (s^2 + omega_r^2) with
// c = K_s K_t / (J_m R_g) and omega_r^2 = K_s / (J_m R_g^2) + K_s / J_l (see ttc_ip.hpp), and the
// loop closed with unit feedback gives
//
//   tau_s / tau_s^ref = c {(K_d g_pd + K_p) s^2 + (K_p g_pd + K_i) s + K_i g_pd} / D_en^PID(s)
//   (A.2) D_en^PID(s) = s (s + g_pd)(s^2 + omega_r^2) + c {(K_d g_pd + K_p) s^2 + ...} (A.3)
//
// The numerator of (A.2) (two zeros, with K_d g_pd + K_p on s^2) fixes the structure: all three
// terms act on the error, the derivative through g_pd s / (s + g_pd). With g_pd -> infinity it is
// the ideal PID of (A.1).
//
// State space (x1 the error integral, x2 = g_pd / (s + g_pd) e):
//   x1' = e,  x2' = -g_pd x2 + g_pd e,  y = K_i x1 - K_d g_pd x2 + (K_p + K_d g_pd) e.
// Input e = tau_s^ref - tau_s [N m], output i_q' [A].

#include "rt_core/linear/lti.hpp"
#include "rt_core/linear/state_space.hpp"

namespace jointrig {

class TtcPid {
 public:
  struct Params {
    double K_p = 0.0;         ///< K_p, proportional gain [A / (N m)]
    double K_i = 0.0;         ///< K_i, integral gain [A / (N m s)]
    double K_d = 0.0;         ///< K_d, derivative gain [A s / (N m)]
    double g_pd_rad_s = 0.0;  ///< g_pd, pseudo differentiator bandwidth [rad/s]
    void validate() const;
  };

  static StateSpace model(const Params& p);
  /// Back-calculation anti-windup (Diagram::back_calculation; see
  /// rt_core/controllers/controller.hpp): while the controller's command is limited by e =
  /// i_applied - i_commanded [A],
  ///   x1' = e_tau + e / (K_i T_t),   x2 unchanged,
  /// so that the integral part K_i x1 tracks the applied current with the time constant
  /// `tracking_time_s` (ttc_pid uses 1 / g_ts of the placed poles; Astrom's sqrt(T_i T_d) is not
  /// available, K_p may be negative). The pseudo differentiator's state is a filter of the error
  /// and does not wind up. Back-calculation rather than conditional integration: linear in e, so
  /// it joins the controller's one precomputed saturation column.
  static Eigen::VectorXd back_calculation(const Params& p, double tracking_time_s);

  TtcPid(const Params& p, double period_s);
  /// Current reference i_q' [A] for this sample's error [N m].
  double step(double error_Nm) noexcept;
  void reset() noexcept { lti_.reset(); }

 private:
  DiscreteLti lti_;
};

}  // namespace jointrig
