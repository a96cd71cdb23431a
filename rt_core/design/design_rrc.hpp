#pragma once
// Gain design of the conventional load-side torque control based on RRC (Fig. 2.13) by the
// stability indices (coefficient diagram method), Section 2.4.2. The closed loop (2.33)-(2.35)
// from tau_l^cmd to tau_l^ext has the characteristic polynomial
//
//   s^5 + a_4 s^4 + a_3 s^3 + a_2 s^2 + a_1 s + a_0                                   (2.35)
//   a_4 = K_t K_vf alpha / J_m,           a_3 = omega_ar^2 + K_s alpha / (J_m R_g^2),
//   a_2 = omega_ar^2 a_4,                 a_1 = omega_ae^2 K_s alpha (K_t K_pf + 1/R_g) / (J_m
//   R_g), a_0 = omega_ae^2 K_s K_t K_if alpha / (J_m R_g)                                   (2.34)
//
// with the stability indices gamma_i = a_i^2 / (a_{i-1} a_{i+1}) (i = 1..4) and the equivalent
// time constant tau_c = a_1 / a_0. The design formulas (2.38)-(2.42) are missing from the text;
// their reconstruction, and why tau_c is not free (a_2 = omega_ar^2 a_4 forces
// tau_c = gamma_1 gamma_2 sqrt(gamma_3) / omega_ar, 5 sqrt(2) / omega_ar for the binomial
// indices, as Table 2.2 prints), is in rt_core/RRC_DESIGN.md.
//
// All values are nominal: K_tn, J_mn, J_ln, K_sn, R_g and K_en (omega_ae, omega_ar of (2.36),
// (2.37) with K_e = K_en).

#include <array>

#include "rt_core/core/plant_params.hpp"

namespace jointrig {

/// gamma_1..gamma_4; the default is the binomial polynomial of 5th order, (s + p)^5.
struct StabilityIndices {
  double gamma1 = 2.5;
  double gamma2 = 2.0;
  double gamma3 = 2.0;
  double gamma4 = 2.5;
};

struct RrcLtcDesign {
  double alpha = 0.0;               ///< resonance ratio gain [-]
  double K_vf = 0.0;                ///< motor velocity feedback gain [A s / rad]
  double K_pf = 0.0;                ///< torque proportional gain on tau_l^ext [A / (N m)]
  double K_if = 0.0;                ///< torque integral gain [A / (N m s)]
  double tau_c_s = 0.0;             ///< equivalent time constant a_1 / a_0 [s]
  std::array<double, 6> a{};        ///< a_0..a_5 of (2.35), a_5 = 1
  double H_r = 0.0;                 ///< resonance ratio omega_r2^RRC / omega_ar by (2.48) [-]
  double omega_r_rrc_rad_s = 0.0;   ///< (2.31), without environment
  double omega_r1_rrc_rad_s = 0.0;  ///< (2.45) with alpha
  double omega_r2_rrc_rad_s = 0.0;  ///< (2.46) with alpha
  double omega_r1_rad_s = 0.0;      ///< (2.45) with alpha = 1 (Table 2.2's omega_r1)
  double omega_r2_rad_s = 0.0;      ///< (2.46) with alpha = 1 (Table 2.2's omega_r2)
};

/// Resonances (2.44)-(2.46) of the motor current to motor velocity response with a bilateral
/// environment K_e and J'_m = J_m / alpha: {omega_r1, omega_r2} [rad/s].
std::array<double, 2> rrc_resonances_rad_s(const PlantParams& nominal, double Ke_Nm_rad,
                                           double alpha);

/// Throws std::invalid_argument naming the field (Ken_Nm_rad, gamma_i) or the gain that would not
/// be realisable (alpha <= 0).
RrcLtcDesign design_rrc_ltc(const PlantParams& nominal, double Ken_Nm_rad,
                            const StabilityIndices& gamma = {});

}  // namespace jointrig
