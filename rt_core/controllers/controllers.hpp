#pragma once
// The controller compositions, one file each; controller.cpp keeps the registry of names.
// Every builder validates its options with OptionReader, designs the gains and wires the blocks.
//
// Convention for the linear analysis: a controller with an outer integral loop feeds the
// quantity it regulates into the integral path's error sum through a separate signal named
// "loop_feedback" (a gain(1.0) copy, used by that error sum only). Cutting "loop_feedback" leaves
// the dissertation's open loop G_op (e.g. (2.52)-(2.57)), with G_cl = G_op / (1 + G_op).

#include "rt_core/controllers/controller.hpp"

namespace jointrig {

struct BuiltController {
  Diagram diagram;
  Design design;
};

/// `none`: no control, i_q^ref = ref [A] (open-loop current command, e.g. for identification).
BuiltController build_none(const ControllerSpec& spec, const PlantParams& plant);
/// `dob`: DOB-based motor acceleration control, Fig. 2.6; ref = a_m^ref [rad/s^2].
BuiltController build_dob(const ControllerSpec& spec, const PlantParams& plant);
/// `ltc_dob`: load-side torque control with DOB and LTOB, Fig. 2.8; ref = tau_l^cmd [N m].
/// Options g_dm_rad_s (628), g_dl_rad_s (350). Gains: C_t_per_kgm2 = 1/J_ln.
BuiltController build_ltc_dob(const ControllerSpec& spec, const PlantParams& plant);
/// `rrc_ltc`: conventional load-side torque control based on RRC, Fig. 2.13; ref = tau_l^cmd
/// [N m]. Options Ken_Nm_rad (plant Ke_Nm_rad), g_dm_rad_s (628). Gains alpha [-], K_vf [A s/rad],
/// K_pf [A/(N m)], K_if [A/(N m s)] by the binomial design (design_rrc.hpp).
BuiltController build_rrc_ltc(const ControllerSpec& spec, const PlantParams& plant);
/// `ttc_mnc`: I-P TTC with VDO and MNC, Fig. 3.4; ref = tau_s^ref [N m]. Three poles (default
/// 350, 350, 350 rad/s); options g_dl_rad_s (350), g_dm_rad_s (628). Gains K_i1 [A/(N m s)],
/// K_pt [A/(N m)], f_s [A s/rad] by (3.18)-(3.21).
BuiltController build_ttc_mnc(const ControllerSpec& spec, const PlantParams& plant);
/// `ttc_pid`: PID-type TTC with pseudo differentiator and MNC, Fig. A.2; ref = tau_s^ref [N m].
/// Four poles (default 350 rad/s each); option g_dm_rad_s (628). Gains K_p [A/(N m)],
/// K_i [A/(N m s)], K_d [A s/(N m)], g_pd_rad_s by (A.5)-(A.9).
BuiltController build_ttc_pid(const ControllerSpec& spec, const PlantParams& plant);

/// `errc_ltc`: load-side torque control on the ERRC, Fig. 4.12; ref = tau_l^cmd [N m].
BuiltController build_errc_ltc(const ControllerSpec& spec, const PlantParams& plant);
/// `force_impulse`: force impulse control, Fig. 5.3; ref = P^cmd [N m s].
BuiltController build_force_impulse(const ControllerSpec& spec, const PlantParams& plant);
/// `force_impulse_ltc`: torque control by force impulse control, Fig. 5.5; ref = tau^cmd [N m].
BuiltController build_force_impulse_ltc(const ControllerSpec& spec, const PlantParams& plant);
/// `velocity_pi`: motor-side PI velocity control with FPIDO, Fig. 4.8; ref = omega_m^ref [rad/s].
BuiltController build_velocity_pi(const ControllerSpec& spec, const PlantParams& plant);

}  // namespace jointrig
