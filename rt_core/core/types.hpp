#pragma once
// The value types that cross the Rig interface, and the sign conventions of the whole project.
//
// Sign conventions (the only place they are written down; tests/rt_core/core/conventions_test.cpp
// holds the simulated and the linear plant to them):
//  - Positive motor angle theta_m, velocity omega_m and q-axis current iq turn the motor in the
//    same direction: K_t iq > 0 accelerates the motor positively.
//  - The load side moves in the same direction as the motor through the gear: an ideal rigid gear
//    gives theta_l = theta_m / R_g.
//  - Torsion torque is the spring torque transmitted from the gear output to the load:
//      tau_s = K_s (theta_m / R_g - theta_l) + D_s (omega_m / R_g - omega_l),
//    so tau_s > 0 accelerates the load positively and loads the motor by tau_s / R_g.
//  - The external torque tau_l^ext is the torque that the environment (a hand, a wall, the
//    disturbance actuator) exerts *against* positive load motion, as in (2.65):
//      J_l a_l = tau_s - tau_l^ext.
//    A wall at theta_c gives tau_l^ext = K_e (theta_l - theta_c) + D_e omega_l while in contact;
//    the disturbance actuator's torque tau_d, positive in the load's positive direction, enters as
//    tau_l^ext = -tau_d. Hence the printed back-forward drivability G_bf = a_l / tau_l^ext is
//    negative at low frequency (-1/J_l), and its magnitude is compared with the ideal 1/J_ln.
//  - Motor side, (2.9): J_m a_m = K_t iq - D_m omega_m - tau_f - tau_s / R_g.
// All quantities are SI: rad, rad/s, rad/s^2, A, N m, s.

#include <cstdint>

namespace jointrig {

/// One bit per measured channel of Sensors.
enum class Channel : std::uint32_t {
  motor_angle = 1u << 0,
  motor_velocity = 1u << 1,
  current = 1u << 2,
  torsion_torque = 1u << 3,
  load_acceleration = 1u << 4,
  load_angle = 1u << 5,
  disturbance_torque = 1u << 6,
  load_velocity = 1u << 7,
};

/// One sample of everything the rig measures, read once per tick.
struct Sensors {
  double theta_m_rad = 0.0;    ///< motor-side angle theta_m [rad]
  double omega_m_rad_s = 0.0;  ///< motor-side velocity omega_m (drive's estimate) [rad/s]
  double iq_A = 0.0;           ///< measured q-axis current i_q [A]
  double tau_s_Nm = 0.0;       ///< torsion torque tau_s from the torque sensor [N m]
  double a_l_rad_s2 = 0.0;     ///< load-side angular acceleration a_l [rad/s^2]
  double theta_l_rad = 0.0;    ///< load-side angle theta_l where measured [rad]
  double omega_l_rad_s = 0.0;  ///< load-side velocity omega_l where measured [rad/s]
  double tau_d_Nm = 0.0;       ///< torque applied by the disturbance actuator tau_d [N m]
  std::uint32_t valid = 0;     ///< OR of Channel bits that hold a fresh, valid value
  std::uint64_t sequence = 0;  ///< increments with every fresh sensor frame (staleness check)

  [[nodiscard]] bool has(Channel c) const { return (valid & static_cast<std::uint32_t>(c)) != 0; }
};

/// One tick's commands to the rig.
struct Actuation {
  double iq_ref_A = 0.0;      ///< q-axis current reference i_q^ref of the joint motor [A]
  double tau_d_cmd_Nm = 0.0;  ///< disturbance actuator torque command tau_d (load direction) [N m]
};

/// Result of a real-time rig call; never an exception.
enum class RigStatus : std::uint8_t { ok, stale, fault, not_active };

}  // namespace jointrig
