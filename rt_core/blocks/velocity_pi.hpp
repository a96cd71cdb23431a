#pragma once
// Motor-side PI velocity control, Fig. 4.8, (4.1)-(4.3):
//
//   i_q^ctrl = (K_ps + K_is / s) (omega_m^ref - omega_m)
//
// With the motor J_m omega_m' = K_t i_q - D_m omega_m (the FPIDO removes tau_s / R_g) this gives
//   omega_m / omega_m^ref = (K_t/J_m)(K_ps s + K_is) / (s^2 + (K_t K_ps + D_m)/J_m s + K_t
//   K_is/J_m)
// and, with the gains of (4.2)-(4.3) (design_velocity_pi() in design_errc.hpp), the denominator
// s^2 + 2 zeta_s omega_n s + omega_n^2 of (4.1).
//
// State x = integral of the velocity error [rad]. Inputs [omega_m^ref [rad/s], omega_m [rad/s]],
// output i_q^ctrl [A]:  x' = omega_m^ref - omega_m,  y = K_is x + K_ps (omega_m^ref - omega_m).

#include "rt_core/linear/lti.hpp"
#include "rt_core/linear/state_space.hpp"

namespace jointrig {

class VelocityPi {
 public:
  struct Params {
    double Kps_A_s_rad = 0.0;  ///< K_ps, velocity proportional gain [A / (rad/s)]   (4.2)
    double Kis_A_rad = 0.0;    ///< K_is, velocity integral gain [A / rad]           (4.3)
    void validate() const;
  };

  static StateSpace model(const Params& p);
  /// Back-calculation anti-windup (Diagram::back_calculation; see
  /// rt_core/controllers/controller.hpp): while the controller's command is limited by e =
  /// i_applied - i_commanded [A],
  ///   x' = omega_m^ref - omega_m + e / K_ps,
  /// i.e. the integral part K_is x tracks the applied current with the time constant
  /// T_t = T_i = K_ps / K_is, the PI's own integral time (the usual choice for a PI without a D
  /// part; about 2 zeta / omega_n with (4.2)-(4.3)). Back-calculation rather than conditional
  /// integration: it is linear in e, so it joins the controller's one precomputed saturation
  /// column, and it unwinds the integral smoothly rather than freezing it where it was.
  static Eigen::VectorXd back_calculation(const Params& p);

  VelocityPi(const Params& p, double period_s);
  /// Current command i_q^ctrl [A] for this sample.
  double step(double omega_m_ref_rad_s, double omega_m_rad_s) noexcept;
  void reset() noexcept { lti_.reset(); }

 private:
  DiscreteLti lti_;
};

}  // namespace jointrig
