#pragma once
// Motor-side normalization compensator (MNC), Section 3.2.1, Fig. 3.2, (3.1): a DOB of the motor
// side that also reads the torsion torque sensor, so that it estimates only the mismatching
// disturbance tau_dm of (2.9) (friction, parameter variations) and not the load torque tau_s/R_g:
//
//   tau_dm_hat = g_dm / (s + g_dm) (K_tn i_q - J_mn s omega_m - tau_s / R_g)
//              = g_dm / (s + g_dm) (K_tn i_q + J_mn g_dm omega_m - tau_s / R_g)
//                - J_mn g_dm omega_m                                               (3.1)
//
// It is the DOB of dob.hpp (2.3) with one more input. Fed forward as i_q^ref += tau_dm_hat / K_tn,
// it leaves the motor J_mn s omega_m = K_tn i_q' - tau_s / R_g (the "plant controlled by the MNC"
// that (3.12) and (2.34) assume), up to the low pass g_dm / (s + g_dm).
//
// State space (one state, the filter output):
//   x' = -g_dm x + g_dm K_tn i_q + g_dm^2 J_mn omega_m - (g_dm / R_g) tau_s,
//   y  = x - g_dm J_mn omega_m.
// Inputs [i_q [A], omega_m [rad/s], tau_s [N m]], output tau_dm_hat [N m]. Neither i_q nor tau_s
// has feedthrough, so a controller may feed its own current reference back.

#include "rt_core/linear/lti.hpp"
#include "rt_core/linear/state_space.hpp"

namespace jointrig {

class Mnc {
 public:
  struct Params {
    double g_dm_rad_s = 0.0;  ///< g_dm, compensator bandwidth [rad/s]
    double Kt_Nm_A = 0.0;     ///< K_tn, nominal torque constant [N m / A]
    double Jm_kgm2 = 0.0;     ///< J_mn, nominal motor inertia [kg m^2]
    double Rg = 0.0;          ///< R_g, gear ratio [-]
    void validate() const;
  };

  static StateSpace model(const Params& p);

  Mnc(const Params& p, double period_s);
  /// Estimated mismatching disturbance tau_dm_hat [N m] of this sample.
  double step(double iq_A, double omega_m_rad_s, double tau_s_Nm) noexcept;
  void reset() noexcept { lti_.reset(); }

 private:
  DiscreteLti lti_;
};

}  // namespace jointrig
