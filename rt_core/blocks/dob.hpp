#pragma once
// Disturbance observer (DOB) of the motor side, Fig. 2.2, (2.3)-(2.4):
//
//   tau_m^dis_hat = g_dm / (s + g_dm) (K_tn i_q + J_mn g_dm omega_m) - J_mn g_dm omega_m   (2.3)
//
// so that, for the disturbance of (2.1), tau_m^dis_hat / tau_m^dis = g_dm / (s + g_dm)     (2.4).
// The pseudo-derivative form avoids differentiating the encoder velocity.
//
// State space (one state x, the filter output):
//   x' = -g_dm x + g_dm K_tn i_q + g_dm^2 J_mn omega_m,   y = x - g_dm J_mn omega_m.
// Inputs [i_q [A], omega_m [rad/s]], output tau_m^dis_hat [N m]. The i_q input has no
// feedthrough, so a controller may feed its own current reference back into it.

#include "rt_core/linear/lti.hpp"
#include "rt_core/linear/state_space.hpp"

namespace jointrig {

class Dob {
 public:
  struct Params {
    double g_dm_rad_s = 0.0;  ///< g_dm, observer bandwidth [rad/s]
    double Kt_Nm_A = 0.0;     ///< K_tn, nominal torque constant [N m / A]
    double Jm_kgm2 = 0.0;     ///< J_mn, nominal motor inertia [kg m^2]
    void validate() const;
  };

  static StateSpace model(const Params& p);

  Dob(const Params& p, double period_s);
  /// Estimated motor-side disturbance torque [N m] from this sample's current and velocity.
  double step(double iq_A, double omega_m_rad_s) noexcept;
  void reset() noexcept { lti_.reset(); }

 private:
  DiscreteLti lti_;
};

}  // namespace jointrig
