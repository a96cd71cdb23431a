#pragma once
// Gain design of chapters 4 and 5: the ERRC load-side torque controller by stability indices
// (4.7)-(4.18), the force impulse controller by a quadruple root (5.3)-(5.9), the motor-side PI
// velocity control (4.1)-(4.3) and the first-order LVOB. Plain functions returning the blocks'
// Params; each throws std::invalid_argument naming the offending field.
//
// Characteristic polynomial (4.7)-(4.8), c = K_sn beta / R_g, omega_ae^2 = K_en / J_ln:
//   a3 = c K_p,  a2 = (omega_re^ERRC)^2 + c K_i = omega_ae^2 + beta K_sn / J_ln + c K_i,
//   a1 = c K_p omega_ae^2,  a0 = c K_i omega_ae^2,  a4 = 1,
// stability indices gamma_i = a_i^2 / (a_{i-1} a_{i+1}) and equivalent time constant
// tau_c = a1 / a0. Solving for the gains (the printed (4.9), (4.11) and (4.15) are misprinted; see
// rt_core/MISPRINTS.md):
//   beta = K_en (gamma1 gamma2 gamma3 - gamma1 - gamma3) / (K_sn gamma1)           (4.9)
//   K_i  = R_g gamma3 omega_ae^2 / (K_sn gamma1 beta)                              (4.10)
//   K_p  = R_g gamma3 sqrt(gamma2) omega_ae / (K_sn beta)                          (4.11)
//   H_r  = omega_re^ERRC / omega_ae = sqrt((gamma1 gamma2 - 1) gamma3 / gamma1)    (4.12)
//   tau_c = gamma1 sqrt(gamma2) / omega_ae                                         (4.17)
// Binomial indices gamma = (8/3, 9/4, 8/3) (printed rounded as 2.667, 2.25, 2.667) make the
// polynomial (s + omega_ae)^4: beta = 4 K_en / K_sn, K_i = R_g / (4 J_ln),
// K_p = R_g / sqrt(K_en J_ln), H_r = sqrt(5), tau_c = 4 / omega_ae (4.13)-(4.18).

#include "rt_core/blocks/errc.hpp"
#include "rt_core/blocks/force_impulse.hpp"
#include "rt_core/blocks/lvob.hpp"
#include "rt_core/blocks/velocity_pi.hpp"
#include "rt_core/core/plant_params.hpp"

namespace jointrig {

/// Stability indices gamma_1..3 of (4.9)-(4.12); the defaults are the exact binomial values.
struct StabilityIndices {
  double gamma1 = 8.0 / 3.0;
  double gamma2 = 9.0 / 4.0;
  double gamma3 = 8.0 / 3.0;
  void validate() const;
};

/// (4.9)-(4.11) from the nominal K_sn, J_ln, R_g of `nominal` and K_en [N m / rad].
Errc::Params design_errc(const PlantParams& nominal, double Ken_Nm_rad,
                         const StabilityIndices& gamma = {});

/// The closed forms (4.13)-(4.15) of the binomial case.
Errc::Params design_errc_binomial(const PlantParams& nominal, double Ken_Nm_rad);

/// Frequencies that Tables 4.3 and 5.1 print for a design.
struct ErrcFrequencies {
  double omega_ae_rad_s = 0.0;        ///< omega_ae = sqrt(K_en / J_ln) (2.37)
  double omega_re_plant_rad_s = 0.0;  ///< resonance of the plant, omega_ar = sqrt((K_en+K_sn)/J_ln)
  double omega_re_errc_rad_s = 0.0;   ///< omega_re^ERRC = sqrt((K_en + beta K_sn) / J_ln) (4.5)
  double H_r = 0.0;                   ///< omega_re^ERRC / omega_ae (4.12), (4.18), (5.9)
  double tau_c_s = 0.0;               ///< tau_c = a1 / a0 = K_p / K_i (4.17)
};
ErrcFrequencies errc_frequencies(const PlantParams& nominal, double Ken_Nm_rad,
                                 const Errc::Params& gains);

/// Quadruple root at -omega_ae (omega_1 = omega_2 = omega_ae, zeta_1 = zeta_2 = 1), (5.5)-(5.7):
/// beta = 4 K_en / K_sn, K_p = R_g / (4 J_ln), K_v = R_g omega_ae / K_en.
ForceImpulse::Params design_force_impulse(const PlantParams& nominal, double Ken_Nm_rad);

/// Motor-side PI velocity gains (4.2)-(4.3):
///   K_ps = (2 zeta omega_n J_mn - D_mn) / K_tn,  K_is = J_mn omega_n^2 / K_tn.
VelocityPi::Params design_velocity_pi(const PlantParams& nominal, double omega_n_rad_s,
                                      double zeta);

/// First-order LVOB gains for bandwidth g_wl (triple root of the observer at -g_wl, see
/// lvob.hpp and rt_core/LVOB.md): k1 = 3 g_wl, k2 = -3 g_wl^2 / K_sn, k3 = -g_wl^3 / K_sn.
Lvob::Params design_lvob(const PlantParams& nominal, double g_wl_rad_s);

}  // namespace jointrig
