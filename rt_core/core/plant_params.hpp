#pragma once
// Nominal parameters of a joint (one rig profile's [plant] table), the values that controllers
// and gain design are built from. Symbols are those of Tables 3.1, 4.3 and 5.1.

#include <string>

namespace jointrig {

struct PlantParams {
  double Kt_Nm_A = 0.0;      ///< K_tn, torque constant [N m / A]
  double Jm_kgm2 = 0.0;      ///< J_mn, motor-side inertia [kg m^2]
  double Dm_Nms_rad = 0.0;   ///< D_mn, motor viscous friction [N m s / rad]
  double Jl_kgm2 = 0.0;      ///< J_ln, load-side inertia [kg m^2]
  double Ks_Nm_rad = 0.0;    ///< K_sn, torsion spring constant [N m / rad]
  double Rg = 0.0;           ///< R_g, gear ratio (motor turns per load turn) [-]
  double Ke_Nm_rad = 0.0;    ///< K_en, nominal environmental stiffness [N m / rad]
  double g_trq_rad_s = 0.0;  ///< g_trq, torsion torque sensor bandwidth [rad/s]
  double g_acc_rad_s = 0.0;  ///< load accelerometer bandwidth [rad/s]

  /// Throws std::invalid_argument naming the first field that is not positive and finite.
  void validate() const;

  /// omega_a = sqrt(K_s / J_l), anti-resonance of the joint without environment (2.32) [rad/s].
  [[nodiscard]] double omega_a() const;
  /// omega_r = sqrt(K_s / (J_m R_g^2) + K_s / J_l), resonance without environment [rad/s].
  [[nodiscard]] double omega_r() const;
  /// omega_ae = sqrt(K_e / J_l) (2.37) [rad/s].
  [[nodiscard]] double omega_ae() const;
  /// omega_ar = sqrt((K_e + K_s) / J_l) (2.36), the "resonant frequency of plant" of Table 5.1.
  [[nodiscard]] double omega_ar() const;
};

}  // namespace jointrig
