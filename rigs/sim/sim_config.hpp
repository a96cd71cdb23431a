#pragma once
// Configuration of the simulated rig (SimRig): the true plant, its nonlinearities, the
// disturbance actuator, the environment and the sensors. A profile's optional [sim] table sets it
// (rigs/profile/profile.cpp); an experiment plan's "rig" object overrides single keys. Every field
// has a key, listed in sim_fields(), so that both readers and the plan schema name the same fields.
//
// Units are SI. Sign conventions: rt_core/core/types.hpp.

#include <cstdint>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "rt_core/core/plant_params.hpp"
#include "rt_core/core/rig.hpp"

namespace jointrig {

enum class EnvironmentMode : std::uint8_t {
  none,        ///< free load
  unilateral,  ///< a wall at theta_c that pushes back only while penetrated, never pulls
  bilateral,   ///< a spring-damper to theta_c that is always engaged (the linear analysis' K_e)
};

/// How SimRig integrates the plant over a substep (rigs/sim/sim_rig.hpp).
enum class SimIntegrator : std::uint8_t {
  exponential,  ///< exact ZOH of the linear dynamics, nonlinear forces held over the substep
  rk4,          ///< classical fourth-order Runge-Kutta
};

std::string_view to_string(EnvironmentMode m);
std::string_view to_string(SimIntegrator i);
/// Throws std::invalid_argument naming `field` for an unknown mode.
EnvironmentMode environment_mode(const std::string& name, const std::string& field);

/// Length of the simulated rig's command FIFO: the largest command_delay_periods.
inline constexpr int kMaxSimDelayPeriods = 16;

struct SimConfig {
  /// true: the linear, ideal rig of the analysis, whatever the other keys say: no Coulomb
  /// friction, no current or torque saturation, ideal current loop and disturbance actuator,
  /// exact sensors without lag, noise or quantisation, no torsion damping D_s and no environment
  /// damping D_e (the analysis' nominal plant has neither), and a bilateral environment (none
  /// stays none). The inertias (J_l + J_d as one load), K_t, D_m, K_s, R_g, K_e and theta_c are
  /// kept: with the default profile they are the nominal [plant]'s.
  bool ideal = false;
  std::uint64_t seed = 1;  ///< of the sensor noise
  int substeps = 4;        ///< integration steps per control period
  /// The rig's command delay N in control periods: a command written in tick k is applied from
  /// tick k + N on (held over that period), zero before. Not a [sim] key, nor a plan's: it is
  /// the profile's [rig] delay_periods (rigs/profile/profile.hpp), which the analysis and the
  /// pre-run check see too. In [0, 16] (kMaxSimDelayPeriods).
  int command_delay_periods = 0;
  SimIntegrator integrator = SimIntegrator::exponential;

  /// The true plant (Kt, Jm, Dm, Jl, Ks, Rg are used; Ke, g_trq, g_acc are not). J_l is the load
  /// alone; the disturbance actuator's rotor adds disturbance.rotor_inertia_kgm2 to it.
  PlantParams plant;
  double Ds_Nms_rad = 0.0;               ///< D_s, torsion damping [N m s/rad]
  double coulomb_Nm = 0.0;               ///< motor-side Coulomb friction tau_c [N m]
  double coulomb_velocity_rad_s = 0.01;  ///< regularisation: tau_c w / sqrt(w^2 + w_eps^2)
  double current_bandwidth_rad_s = 0.0;  ///< first-order q-axis current loop; 0: ideal
  double max_current_A = 0.0;            ///< drive saturation of i_q^ref; 0: none

  struct Disturbance {
    double rotor_inertia_kgm2 = 0.0;  ///< J_d, rigidly coupled to the load [kg m^2]
    double bandwidth_rad_s = 0.0;     ///< first-order torque loop; 0: ideal
    double max_torque_Nm = 0.0;       ///< saturation of the command; 0: none
  } disturbance;

  struct Environment {
    EnvironmentMode mode = EnvironmentMode::none;
    double Ke_Nm_rad = 0.0;    ///< K_e [N m/rad]
    double De_Nms_rad = 0.0;   ///< D_e [N m s/rad]
    double theta_c_rad = 0.0;  ///< load angle of the wall or of the spring's rest [rad]
  } environment;

  struct Sensors {
    std::int64_t encoder_counts = 0;       ///< motor encoder counts per turn; 0: exact angle
    std::int64_t load_encoder_counts = 0;  ///< load encoder counts per turn; 0: exact angle
    double velocity_filter_rad_s = 0.0;   ///< low-pass of the velocity estimates; 0: exact velocity
    double torque_bandwidth_rad_s = 0.0;  ///< torsion torque sensor lag; 0: none
    double torque_noise_Nm = 0.0;         ///< its noise standard deviation
    double accelerometer_bandwidth_rad_s = 0.0;  ///< load accelerometer lag; 0: none
    double accelerometer_noise_rad_s2 = 0.0;     ///< its noise standard deviation
    double current_noise_A = 0.0;                ///< current sensor noise standard deviation
    double disturbance_torque_noise_Nm = 0.0;    ///< disturbance torque measurement noise
  } sensors;

  /// Defects of the joint, seeded so that the acceptance battery (daemon/acceptance/) can be
  /// shown to catch them. The defaults are no defect: the rig is then bit for bit the one
  /// without them. `ideal` clears them all (the analysis' rig has none).
  struct Defects {
    /// Scales both friction terms of the true plant, D_m and the Coulomb friction: 1.5 is
    /// "+50 % friction" [1].
    double friction_scale = 1.0;
    /// Scales the true torsion stiffness K_s (not D_s): 0.8 is "-20 % stiffness" [1].
    double stiffness_scale = 1.0;
    /// Lost motion in the gear: the full width of a dead zone of the torsion spring, in load-side
    /// rad of twist. Inside |theta_m/R_g - theta_l| <= b/2 the gear transmits no torque (neither
    /// K_s nor D_s); outside, tau_s = K_s (twist - sign(twist) b/2) + D_s twist' [rad].
    double backlash_rad = 0.0;
    /// Added to the torsion torque sensor's reading (the zero error) [N m].
    double torque_offset_Nm = 0.0;
    /// Relative gain error of the torque sensor: it reads (1 + e) tau_s [1].
    double torque_gain_error = 0.0;
    /// Relative error of the true torque constant against the plant's: the motor produces
    /// (1 + e) K_t i_q, while the controllers are designed with the nominal [plant] K_t [1].
    double kt_error = 0.0;
    [[nodiscard]] bool any() const {
      return friction_scale != 1.0 || stiffness_scale != 1.0 || backlash_rad != 0.0 ||
             torque_offset_Nm != 0.0 || torque_gain_error != 0.0 || kt_error != 0.0;
    }
  } defects;

  /// The configuration of a profile without [sim]: the nominal plant, ideal, no environment.
  static SimConfig nominal(const PlantParams& plant);

  /// This configuration with `ideal` applied (the one that SimRig runs).
  [[nodiscard]] SimConfig effective() const;

  /// Throws std::invalid_argument naming the field ("sim.sensors.torque_noise_Nm").
  void validate() const;

  /// Total load-side inertia J_l + J_d [kg m^2].
  [[nodiscard]] double load_inertia_kgm2() const {
    return plant.Jl_kgm2 + disturbance.rotor_inertia_kgm2;
  }
};

/// The keys of a [sim] table (relative to it, e.g. "sensors.torque_noise_Nm"), with their kind.
struct SimField {
  enum class Kind : std::uint8_t { positive, non_negative, finite, boolean, count, name };
  std::string_view key;
  Kind kind;
  std::string_view doc;
};
const std::vector<SimField>& sim_fields();

/// Sets one field by key; the value is checked against the field's kind. Throws
/// std::invalid_argument naming prefix + key for an unknown key or a bad value.
void set_sim_number(SimConfig& c, std::string_view key, double value, const std::string& prefix);
void set_sim_bool(SimConfig& c, std::string_view key, bool value, const std::string& prefix);
void set_sim_string(SimConfig& c, std::string_view key, const std::string& value,
                    const std::string& prefix);

/// `base` with each setting applied by key (prefixed "rig." in errors), then validated. Throws
/// std::invalid_argument naming the field.
SimConfig with_settings(SimConfig base, std::span<const RigSetting> settings);

}  // namespace jointrig
