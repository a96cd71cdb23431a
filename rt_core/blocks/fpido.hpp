#pragma once
// Force and position sensors integrated disturbance observer (FPIDO), Figs. 4.6-4.7 [94]: a
// motor-side DOB (2.3) that takes the torsion torque from the torque sensor instead of
// estimating it. The reaction tau_s / R_g is compensated directly from the measurement, and only
// the rest of the motor-side disturbance (friction, parameter variation) is estimated through
// the DOB low-pass g_dm / (s + g_dm):
//
//   tau_dis_hat = g_dm / (s + g_dm) (K_tn i_q^ref - J_mn s omega_m - tau_s / R_g) + tau_s / R_g
//
// With i_q^ref = i_q^ctrl + tau_dis_hat / K_tn and the motor J_m omega_m' = K_t i_q - tau_m^dis,
// tau_m^dis = tau_s / R_g + tau_m^oth, the disturbance left on the motor side is (Fig. 4.7)
//
//   tau_m^dis - tau_dis_hat = s / (s + g_dm) (tau_m^oth + (1 - L_trq(s)) tau_s / R_g),
//   L_trq(s) = g_trq / (s + g_trq)  (the torque sensor; L_trq = 1 for an ideal sensor),
//
// so with the 1 kHz sensor the torsion torque no longer disturbs the motor side (Section 4.2) and
// the velocity loop of Fig. 4.8 sees a free motor inertia.
//
// State space of the observer (one state z, the low-pass output plus g_dm J_mn omega_m):
//   z' = -g_dm z + g_dm (K_tn i_q^ref + g_dm J_mn omega_m - tau_s / R_g)
//   tau_dis_hat = z - g_dm J_mn omega_m + tau_s / R_g
// Inputs [i_q^ref [A], omega_m [rad/s], tau_s [N m] (measured)], output tau_dis_hat [N m]. i_q has
// no feedthrough, so a controller feeds its own current reference back into it.

#include "rt_core/linear/lti.hpp"
#include "rt_core/linear/state_space.hpp"

namespace jointrig {

class Fpido {
 public:
  struct Params {
    double g_dm_rad_s = 0.0;  ///< g_dm, FPIDO bandwidth [rad/s] (628 in Tables 4.3, 5.1)
    double Kt_Nm_A = 0.0;     ///< K_tn, nominal torque constant [N m / A]
    double Jm_kgm2 = 0.0;     ///< J_mn, nominal motor inertia [kg m^2]
    double Rg = 0.0;          ///< R_g, gear ratio [-]
    /// g_trq, bandwidth of the torque sensor path L_trq of Fig. 4.7 [rad/s], used by
    /// residual_model() only (the observer takes the sensor's output as it is); 0: ideal sensor.
    double g_trq_rad_s = 0.0;
    void validate() const;
  };

  /// The observer, inputs [i_q^ref, omega_m, tau_s], output tau_dis_hat (see above).
  static StateSpace model(const Params& p);

  /// Fig. 4.7: the motor-side disturbance left after compensation, from inputs
  /// [tau_m^oth [N m], tau_s [N m] (true, before the sensor)] to output
  /// tau_m^dis - tau_dis_hat [N m] = s/(s+g_dm) (tau_m^oth + (1 - L_trq) tau_s / R_g).
  /// With g_trq_rad_s == 0 (ideal sensor) the tau_s path is zero.
  static StateSpace residual_model(const Params& p);

  Fpido(const Params& p, double period_s);
  /// Motor-side disturbance compensation tau_dis_hat [N m] for this sample.
  double step(double iq_ref_A, double omega_m_rad_s, double tau_s_Nm) noexcept;
  void reset() noexcept { lti_.reset(); }

 private:
  DiscreteLti lti_;
};

}  // namespace jointrig
