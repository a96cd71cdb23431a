#pragma once
// Safety limits of one rig profile ([limits] table), enforced by the supervisor in the tick.

namespace jointrig {

struct Limits {
  double current_A = 0.0;              ///< |i_q^ref| and |i_q| limit [A]
  double torsion_torque_Nm = 0.0;      ///< |tau_s| limit [N m]
  double load_velocity_rad_s = 0.0;    ///< |omega_l| limit [rad/s]
  double load_angle_min_rad = 0.0;     ///< lower end of the allowed load angle window [rad]
  double load_angle_max_rad = 0.0;     ///< upper end of the allowed load angle window [rad]
  double disturbance_torque_Nm = 0.0;  ///< |tau_d| limit of the disturbance actuator [N m]
};

}  // namespace jointrig
