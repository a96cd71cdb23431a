#pragma once
// A small, complete rig profile as TOML text, for tests that break or extend one key at a time.

#include <string>

namespace jointrig::test {

/// Every required section and key of a profile (rigs/profile/profile.hpp), nothing optional.
inline std::string minimal_profile_toml() {
  return R"([rig]
name = "t"
period_s = 125e-6
[plant]
Kt_Nm_A = 0.49
Jm_kgm2 = 1.44e-4
Dm_Nms_rad = 9.8e-4
Jl_kgm2 = 0.1552
Ks_Nm_rad = 12583.0
Rg = 50.0
Ke_Nm_rad = 2592.0
g_trq_rad_s = 6280.0
g_acc_rad_s = 6280.0
[limits]
current_A = 12.0
torsion_torque_Nm = 30.0
load_velocity_rad_s = 10.0
load_angle_min_rad = -3.2
load_angle_max_rad = 3.2
disturbance_torque_Nm = 20.0
)";
}

}  // namespace jointrig::test
