#include "rigs/sim/sim_config.hpp"

#include <cmath>
#include <functional>
#include <stdexcept>

namespace jointrig {

namespace {

using Kind = SimField::Kind;

struct NumberField {
  SimField field;
  std::function<double&(SimConfig&)> ref;  // for Kind::count, a double view is not used
};

// Integer fields are set through these, the others through `ref`.
struct CountField {
  SimField field;
  std::function<void(SimConfig&, std::int64_t)> set;
  std::int64_t min;
  std::int64_t max;
};

const std::vector<NumberField>& number_fields() {
  static const std::vector<NumberField> table = {
      {{"plant.Kt_Nm_A", Kind::positive, "true torque constant K_t [N m/A]"},
       [](SimConfig& c) -> double& { return c.plant.Kt_Nm_A; }},
      {{"plant.Jm_kgm2", Kind::positive, "true motor-side inertia J_m [kg m^2]"},
       [](SimConfig& c) -> double& { return c.plant.Jm_kgm2; }},
      {{"plant.Dm_Nms_rad", Kind::non_negative, "true motor viscous friction D_m [N m s/rad]"},
       [](SimConfig& c) -> double& { return c.plant.Dm_Nms_rad; }},
      {{"plant.Jl_kgm2", Kind::positive, "true load inertia J_l without the disturbance rotor"},
       [](SimConfig& c) -> double& { return c.plant.Jl_kgm2; }},
      {{"plant.Ks_Nm_rad", Kind::positive, "true torsion stiffness K_s [N m/rad]"},
       [](SimConfig& c) -> double& { return c.plant.Ks_Nm_rad; }},
      {{"plant.Rg", Kind::positive, "gear ratio R_g"},
       [](SimConfig& c) -> double& { return c.plant.Rg; }},
      {{"plant.Ds_Nms_rad", Kind::non_negative, "torsion damping D_s [N m s/rad]"},
       [](SimConfig& c) -> double& { return c.Ds_Nms_rad; }},
      {{"plant.coulomb_Nm", Kind::non_negative, "motor-side Coulomb friction [N m]"},
       [](SimConfig& c) -> double& { return c.coulomb_Nm; }},
      {{"plant.coulomb_velocity_rad_s", Kind::positive,
        "velocity below which Coulomb friction is regularised [rad/s]"},
       [](SimConfig& c) -> double& { return c.coulomb_velocity_rad_s; }},
      {{"drive.current_bandwidth_rad_s", Kind::non_negative,
        "first-order current loop bandwidth; 0: ideal [rad/s]"},
       [](SimConfig& c) -> double& { return c.current_bandwidth_rad_s; }},
      {{"drive.max_current_A", Kind::non_negative, "current saturation; 0: none [A]"},
       [](SimConfig& c) -> double& { return c.max_current_A; }},
      {{"disturbance.rotor_inertia_kgm2", Kind::non_negative,
        "disturbance actuator rotor inertia J_d, coupled to the load [kg m^2]"},
       [](SimConfig& c) -> double& { return c.disturbance.rotor_inertia_kgm2; }},
      {{"disturbance.bandwidth_rad_s", Kind::non_negative,
        "disturbance torque loop bandwidth; 0: ideal [rad/s]"},
       [](SimConfig& c) -> double& { return c.disturbance.bandwidth_rad_s; }},
      {{"disturbance.max_torque_Nm", Kind::non_negative, "disturbance torque saturation; 0: none"},
       [](SimConfig& c) -> double& { return c.disturbance.max_torque_Nm; }},
      {{"environment.Ke_Nm_rad", Kind::non_negative, "environment stiffness K_e [N m/rad]"},
       [](SimConfig& c) -> double& { return c.environment.Ke_Nm_rad; }},
      {{"environment.De_Nms_rad", Kind::non_negative, "environment damping D_e [N m s/rad]"},
       [](SimConfig& c) -> double& { return c.environment.De_Nms_rad; }},
      {{"environment.theta_c_rad", Kind::finite, "load angle of the environment theta_c [rad]"},
       [](SimConfig& c) -> double& { return c.environment.theta_c_rad; }},
      {{"sensors.velocity_filter_rad_s", Kind::non_negative,
        "low-pass of the encoder velocity estimates; 0: exact velocity [rad/s]"},
       [](SimConfig& c) -> double& { return c.sensors.velocity_filter_rad_s; }},
      {{"sensors.torque_bandwidth_rad_s", Kind::non_negative,
        "torsion torque sensor bandwidth; 0: no lag [rad/s]"},
       [](SimConfig& c) -> double& { return c.sensors.torque_bandwidth_rad_s; }},
      {{"sensors.torque_noise_Nm", Kind::non_negative, "torsion torque noise (1 sigma) [N m]"},
       [](SimConfig& c) -> double& { return c.sensors.torque_noise_Nm; }},
      {{"sensors.accelerometer_bandwidth_rad_s", Kind::non_negative,
        "load accelerometer bandwidth; 0: no lag [rad/s]"},
       [](SimConfig& c) -> double& { return c.sensors.accelerometer_bandwidth_rad_s; }},
      {{"sensors.accelerometer_noise_rad_s2", Kind::non_negative,
        "load acceleration noise (1 sigma) [rad/s^2]"},
       [](SimConfig& c) -> double& { return c.sensors.accelerometer_noise_rad_s2; }},
      {{"sensors.current_noise_A", Kind::non_negative, "current sensor noise (1 sigma) [A]"},
       [](SimConfig& c) -> double& { return c.sensors.current_noise_A; }},
      {{"sensors.disturbance_torque_noise_Nm", Kind::non_negative,
        "disturbance torque measurement noise (1 sigma) [N m]"},
       [](SimConfig& c) -> double& { return c.sensors.disturbance_torque_noise_Nm; }},
      {{"defects.friction_scale", Kind::non_negative,
        "scale of the true D_m and Coulomb friction; 1: none [1]"},
       [](SimConfig& c) -> double& { return c.defects.friction_scale; }},
      {{"defects.stiffness_scale", Kind::positive, "scale of the true K_s; 1: none [1]"},
       [](SimConfig& c) -> double& { return c.defects.stiffness_scale; }},
      {{"defects.backlash_rad", Kind::non_negative,
        "lost motion: width of the torsion spring's dead zone at the load side; 0: none [rad]"},
       [](SimConfig& c) -> double& { return c.defects.backlash_rad; }},
      {{"defects.torque_offset_Nm", Kind::finite, "torsion torque sensor zero offset [N m]"},
       [](SimConfig& c) -> double& { return c.defects.torque_offset_Nm; }},
      {{"defects.torque_gain_error", Kind::finite,
        "torsion torque sensor relative gain error: reads (1 + e) tau_s [1]"},
       [](SimConfig& c) -> double& { return c.defects.torque_gain_error; }},
      {{"defects.kt_error", Kind::finite,
        "relative error of the true K_t: the motor gives (1 + e) K_t i_q [1]"},
       [](SimConfig& c) -> double& { return c.defects.kt_error; }},
  };
  return table;
}

constexpr std::int64_t kMaxSeed = std::int64_t{1} << 53;  // exactly representable in JSON/TOML

const std::vector<CountField>& count_fields() {
  static const std::vector<CountField> table = {
      {{"seed", Kind::count, "seed of the sensor noise"},
       [](SimConfig& c, std::int64_t v) { c.seed = static_cast<std::uint64_t>(v); },
       0,
       kMaxSeed},
      {{"substeps", Kind::count, "integration steps per control period"},
       [](SimConfig& c, std::int64_t v) { c.substeps = static_cast<int>(v); },
       1,
       1024},
      {{"sensors.encoder_counts", Kind::count, "motor encoder counts per turn; 0: exact"},
       [](SimConfig& c, std::int64_t v) { c.sensors.encoder_counts = v; },
       0,
       std::int64_t{1} << 40},
      {{"sensors.load_encoder_counts", Kind::count, "load encoder counts per turn; 0: exact"},
       [](SimConfig& c, std::int64_t v) { c.sensors.load_encoder_counts = v; },
       0,
       std::int64_t{1} << 40},
  };
  return table;
}

[[noreturn]] void fail(const std::string& field, const std::string& why) {
  throw std::invalid_argument(field + ": " + why);
}

void check_kind(Kind kind, double v, const std::string& field) {
  if (!std::isfinite(v)) fail(field, "must be finite");
  if (kind == Kind::positive && v <= 0.0) fail(field, "must be positive");
  if (kind == Kind::non_negative && v < 0.0) fail(field, "must not be negative");
}

std::string known_keys() {
  std::string s;
  for (const auto& f : sim_fields()) s += (s.empty() ? "" : ", ") + std::string(f.key);
  return s;
}

}  // namespace

std::string_view to_string(EnvironmentMode m) {
  switch (m) {
    case EnvironmentMode::none:
      return "none";
    case EnvironmentMode::unilateral:
      return "unilateral";
    case EnvironmentMode::bilateral:
      return "bilateral";
  }
  return "none";
}

std::string_view to_string(SimIntegrator i) {
  return i == SimIntegrator::rk4 ? "rk4" : "exponential";
}

EnvironmentMode environment_mode(const std::string& name, const std::string& field) {
  for (const auto m :
       {EnvironmentMode::none, EnvironmentMode::unilateral, EnvironmentMode::bilateral}) {
    if (name == to_string(m)) return m;
  }
  fail(field, "unknown environment mode '" + name + "' (known: none, unilateral, bilateral)");
}

const std::vector<SimField>& sim_fields() {
  static const std::vector<SimField> fields = [] {
    std::vector<SimField> f = {{"ideal", Kind::boolean, "the linear, ideal rig of the analysis"},
                               {"integrator", Kind::name, "exponential or rk4"},
                               {"environment.mode", Kind::name, "none, unilateral or bilateral"}};
    for (const auto& c : count_fields()) f.push_back(c.field);
    for (const auto& n : number_fields()) f.push_back(n.field);
    return f;
  }();
  return fields;
}

void set_sim_number(SimConfig& c, std::string_view key, double value, const std::string& prefix) {
  const std::string field = prefix + std::string(key);
  for (const auto& n : number_fields()) {
    if (n.field.key != key) continue;
    check_kind(n.field.kind, value, field);
    n.ref(c) = value;
    return;
  }
  for (const auto& n : count_fields()) {
    if (n.field.key != key) continue;
    if (!std::isfinite(value) || value != std::floor(value)) fail(field, "must be an integer");
    if (value < static_cast<double>(n.min) || value > static_cast<double>(n.max)) {
      fail(field, "must be in " + std::to_string(n.min) + " ... " + std::to_string(n.max));
    }
    n.set(c, static_cast<std::int64_t>(value));
    return;
  }
  for (const auto& f : sim_fields()) {
    if (f.key == key) fail(field, "must not be a number");
  }
  fail(field, "unknown key (known: " + known_keys() + ")");
}

void set_sim_bool(SimConfig& c, std::string_view key, bool value, const std::string& prefix) {
  if (key == "ideal") {
    c.ideal = value;
    return;
  }
  for (const auto& f : sim_fields()) {
    if (f.key == key) fail(prefix + std::string(key), "must not be true or false");
  }
  fail(prefix + std::string(key), "unknown key (known: " + known_keys() + ")");
}

void set_sim_string(SimConfig& c, std::string_view key, const std::string& value,
                    const std::string& prefix) {
  if (key == "environment.mode") {
    c.environment.mode = environment_mode(value, prefix + std::string(key));
    return;
  }
  if (key == "integrator") {
    if (value == "exponential") {
      c.integrator = SimIntegrator::exponential;
    } else if (value == "rk4") {
      c.integrator = SimIntegrator::rk4;
    } else {
      fail(prefix + std::string(key),
           "unknown integrator '" + value + "' (known: exponential, rk4)");
    }
    return;
  }
  for (const auto& f : sim_fields()) {
    if (f.key == key) fail(prefix + std::string(key), "must not be a string");
  }
  fail(prefix + std::string(key), "unknown key (known: " + known_keys() + ")");
}

SimConfig SimConfig::nominal(const PlantParams& plant) {
  SimConfig c;
  c.ideal = true;
  c.plant = plant;
  c.environment.Ke_Nm_rad = plant.Ke_Nm_rad;
  return c;
}

SimConfig SimConfig::effective() const {
  if (!ideal) return *this;
  SimConfig c = *this;
  c.coulomb_Nm = 0.0;
  c.current_bandwidth_rad_s = 0.0;
  c.max_current_A = 0.0;
  c.disturbance.bandwidth_rad_s = 0.0;
  c.disturbance.max_torque_Nm = 0.0;
  c.Ds_Nms_rad = 0.0;              // the analysis' two-inertia model (2.9) has no D_s
  c.environment.De_Nms_rad = 0.0;  // nor a damped environment: tau_l^ext = K_e theta_l
  if (c.environment.mode == EnvironmentMode::unilateral) {
    c.environment.mode = EnvironmentMode::bilateral;
  }
  c.sensors = Sensors{};
  c.defects = Defects{};
  return c;
}

void SimConfig::validate() const {
  plant.validate();
  SimConfig copy = *this;  // the accessors take a mutable config
  for (const auto& n : number_fields()) {
    check_kind(n.field.kind, n.ref(copy), "sim." + std::string(n.field.key));
  }
  if (substeps < 1) fail("sim.substeps", "must be at least 1");
  if (command_delay_periods < 0 || command_delay_periods > kMaxSimDelayPeriods) {
    fail("rig.delay_periods", "must be between 0 and " + std::to_string(kMaxSimDelayPeriods) +
                                  " (got " + std::to_string(command_delay_periods) + ")");
  }
  if (defects.kt_error <= -1.0) fail("sim.defects.kt_error", "must be above -1");
  if (defects.torque_gain_error <= -1.0) {
    fail("sim.defects.torque_gain_error", "must be above -1");
  }
  if (sensors.encoder_counts < 0) fail("sim.sensors.encoder_counts", "must not be negative");
  if (sensors.load_encoder_counts < 0) {
    fail("sim.sensors.load_encoder_counts", "must not be negative");
  }
}

SimConfig with_settings(SimConfig c, std::span<const RigSetting> settings) {
  for (const auto& s : settings) {
    switch (s.kind) {
      case RigSetting::Kind::number:
        set_sim_number(c, s.key, s.number, "rig.");
        break;
      case RigSetting::Kind::boolean:
        set_sim_bool(c, s.key, s.boolean, "rig.");
        break;
      case RigSetting::Kind::string:
        set_sim_string(c, s.key, s.text, "rig.");
        break;
    }
  }
  c.validate();
  return c;
}

}  // namespace jointrig
