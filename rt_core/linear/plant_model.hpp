#pragma once
// The linear model of the joint, for analysis and for closed-loop tests: the two-inertia system
// of Fig. 2.4 with viscous motor friction D_m, optional torsion damping D_s, a bilateral
// environment spring K_e (and damper D_e) on the load, an optional first-order current loop, and
// optional first-order torque-sensor and accelerometer dynamics (L_trq of A.1, B.4). Sign
// conventions: rt_core/core/types.hpp.
//
//   J_m omega_m' = K_t i_q - D_m omega_m - tau_s / R_g                              (2.9)
//   tau_s        = K_s (theta_m / R_g - theta_l) + D_s (omega_m / R_g - omega_l)
//   J_l omega_l' = tau_s - tau_l^ext,   tau_l^ext = K_e theta_l + D_e omega_l + tau_ext  (2.65)
//
// Inputs:  [i_q^ref [A], tau_ext [N m]], tau_ext being the external torque besides the
//          environment (a hand, or minus the disturbance actuator's torque).
// Outputs: kPlantOutputs, in that order; the first six are the controller inputs of the same name.

#include <array>
#include <string_view>

#include "rt_core/core/plant_params.hpp"
#include "rt_core/linear/state_space.hpp"

namespace jointrig {

inline constexpr std::array<std::string_view, 11> kPlantOutputs = {
    "theta_m_rad",     // motor angle
    "omega_m_rad_s",   // motor velocity
    "iq_A",            // actual current
    "tau_s_Nm",        // measured torsion torque (through L_trq if enabled)
    "a_l_rad_s2",      // measured load acceleration (through the accelerometer lag if enabled)
    "theta_l_rad",     // load angle
    "omega_l_rad_s",   // load velocity
    "a_m_rad_s2",      // motor acceleration
    "tau_ext_Nm",      // total external torque tau_l^ext = K_e theta_l + D_e omega_l + tau_ext
    "tau_s_true_Nm",   // torsion torque before the sensor
    "a_l_true_rad_s2"  // load acceleration before the sensor
};
inline constexpr std::array<std::string_view, 2> kPlantInputs = {"iq_ref_A", "tau_ext_in_Nm"};

struct PlantModelOptions {
  double Ke_Nm_rad = 0.0;                ///< K_e of the bilateral environment; 0: free load
  double De_Nms_rad = 0.0;               ///< D_e environment damping
  double Ds_Nms_rad = 0.0;               ///< D_s torsion damping
  double current_bandwidth_rad_s = 0.0;  ///< first-order current loop; 0: ideal (i_q = i_q^ref)
  bool torque_sensor_lag = false;        ///< tau_s measured through g_trq/(s + g_trq)
  bool accelerometer_lag = false;        ///< a_l measured through g_acc/(s + g_acc)
};

/// Continuous-time model; `p` holds the plant's true parameters (not necessarily nominal).
StateSpace two_inertia_model(const PlantParams& p, const PlantModelOptions& options);

}  // namespace jointrig
