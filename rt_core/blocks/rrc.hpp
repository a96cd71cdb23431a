#pragma once
// Resonance ratio control (RRC), Section 2.4.1, Figs. 2.11 and 2.12, (2.30)-(2.32): feedback of
// the measured torsion torque that makes the motor look lighter, J'_m = J_m / alpha (2.32):
//
//   i_q = alpha i~_q^ref + (1 - alpha) tau_s / (R_g K_tn)
//
// On the motor normalised by the MNC (J_m s omega_m = K_t i_q - tau_s / R_g) this gives
// J_m s omega_m = alpha (K_t i~_q^ref - tau_s / R_g), i.e. (J_m / alpha) s omega_m =
// K_t i~_q^ref - tau_s / R_g, and so
//
//   omega_m / i~_q^ref = (K_t / J_m) alpha (s^2 + omega_a^2) / (s (s^2 + (omega_r^RRC)^2))   (2.30)
//   omega_r^RRC = sqrt(K_s alpha / (J_m R_g^2) + K_s / J_l) (2.31)
//
// without environment, and (2.43)-(2.47) with a bilateral environment K_e. The resonance ratio
// H_r = omega_r^RRC / omega_a is set by alpha. Figures 2.11-2.13 are not legible in the source;
// this is the law for which (2.30), (2.43) and (2.34) hold (tests/rt_core/blocks/rrc_test.cpp).
//
// A static gain: inputs [i~_q^ref [A], tau_s [N m]], output i_q [A].

#include "rt_core/linear/lti.hpp"
#include "rt_core/linear/state_space.hpp"

namespace jointrig {

class Rrc {
 public:
  struct Params {
    double alpha = 0.0;    ///< alpha, resonance ratio gain [-] (1: no RRC)
    double Kt_Nm_A = 0.0;  ///< K_tn, nominal torque constant [N m / A]
    double Rg = 0.0;       ///< R_g, gear ratio [-]
    void validate() const;
  };

  static StateSpace model(const Params& p);

  explicit Rrc(const Params& p);
  /// Current reference i_q [A] for this sample.
  double step(double iq_tilde_A, double tau_s_Nm) const noexcept;

 private:
  double k_cmd_ = 0.0;
  double k_tau_ = 0.0;
};

}  // namespace jointrig
