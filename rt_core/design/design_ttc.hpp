#pragma once
// Pole placement of the torsion torque controllers.
//
// I-P + omega_s feedback TTC (ttc_ip.hpp), (3.18)-(3.21): the closed loop (3.12) has the
// characteristic polynomial s^3 + d_2 s^2 + d_1 s + d_0 of (3.15)-(3.17); matching it with
// (s + P1)(s + P2)(s + P3) = s^3 + g_t2 s^2 + g_t1 s + g_t0 (3.18) gives
//
//   K_i1 = J_mn R_g / (K_sn K_tn) g_t0                                          (3.19)
//   K_pt = J_mn R_g / (K_sn K_tn) {g_t1 - (K_sn / J_ln + K_sn / (J_mn R_g^2))}  (3.20)
//   f_s  = J_mn R_g / K_tn g_t2                                                 (3.21)
//
// PID-type TTC (ttc_pid.hpp), (A.5)-(A.9): (A.3) matched with (s + P1)...(s + P4) =
// s^4 + g_t3 s^3 + g_t2 s^2 + g_t1 s + g_t0 (A.5), in this order:
//
//   g_pd = g_t3                                                                  (A.9)
//   K_i  = J_mn R_g / (K_sn K_tn g_pd) g_t0                                      (A.6)
//   K_p  = J_mn R_g / (K_sn K_tn g_pd) {g_t1 - K_sn K_tn K_i / (J_mn R_g)
//                                       - (K_sn / (J_mn R_g^2) + K_sn / J_ln) g_pd}  (A.7)
//   K_d  = J_mn R_g / (K_sn K_tn g_pd) {g_t2 - (K_sn K_tn K_p / (J_mn R_g)
//                                       + K_sn / (J_mn R_g^2) + K_sn / J_ln)}      (A.8)
//
// Poles are given as positive numbers P_i [rad/s] (closed-loop poles at s = -P_i).
//
// ttc_pid's default, all four poles at P = 350 rad/s (Appendix A.2 compares the two TTCs at the
// same poles), gives K_p = -1.352e-3 A/(N m) on the default profile, and that is (A.7): with
// g_t = (P^4, 4P^3, 6P^2, 4P), (A.6)-(A.7) reduce to
//   K_p = J_mn R_g (15 P^2 - 16 omega_r^2) / (16 K_sn K_tn),
// negative for P < sqrt(16/15) omega_r = 351.8 rad/s: the plant's own stiffness term
// omega_r^2 g_pd already exceeds what g_t1 asks for, and the proportional path has to take a
// little of it back. K_i, K_d stay positive and the four poles are placed (DesignTtc tests).
//
// Both controllers report g_ts_rad_s = g_t0^(1/n) = (P_1 ... P_n)^(1/n), the geometric mean of
// the poles: the common pole g_ts of Table 3.2 when they are all equal.

#include <string>
#include <vector>

#include "rt_core/core/plant_params.hpp"

namespace jointrig {

struct TtcIpDesign {
  double K_i1 = 0.0;                          ///< [A / (N m s)]
  double K_pt = 0.0;                          ///< [A / (N m)]
  double f_s = 0.0;                           ///< [A s / rad]
  double g_t0 = 0.0, g_t1 = 0.0, g_t2 = 0.0;  ///< (3.18) [rad^3/s^3], [rad^2/s^2], [rad/s]
};

struct TtcPidDesign {
  double K_p = 0.0;                                       ///< [A / (N m)]
  double K_i = 0.0;                                       ///< [A / (N m s)]
  double K_d = 0.0;                                       ///< [A s / (N m)]
  double g_pd_rad_s = 0.0;                                ///< pseudo differentiator bandwidth
  double g_t0 = 0.0, g_t1 = 0.0, g_t2 = 0.0, g_t3 = 0.0;  ///< (A.5)
};

/// Coefficients [c_0, ..., c_{n-1}] of prod_i (s + P_i) = s^n + c_{n-1} s^{n-1} + ... + c_0.
/// Throws std::invalid_argument naming `field` unless there are exactly `count` poles, each
/// positive and finite.
std::vector<double> pole_polynomial(const std::vector<double>& poles_rad_s, std::size_t count,
                                    const std::string& field);

/// (3.18)-(3.21) for three poles.
TtcIpDesign design_ttc_ip(const PlantParams& nominal, const std::vector<double>& poles_rad_s);

/// (A.5)-(A.9) for four poles.
TtcPidDesign design_ttc_pid(const PlantParams& nominal, const std::vector<double>& poles_rad_s);

}  // namespace jointrig
