#pragma once
// Rig profiles: TOML files under rigs/profiles/, compiled into the binaries so that a profile
// can be named ("default", "printed") from anywhere, or loaded from a path.
// Every key is checked: a missing, negative or non-finite value, or an unknown key, is an error
// that names the key and the file.

#include <stdexcept>
#include <string>
#include <vector>

#include "rigs/can_config.hpp"
#include "rigs/sim_config.hpp"
#include "rt_core/field_error.hpp"
#include "rt_core/limits.hpp"
#include "rt_core/plant_params.hpp"

namespace jointrig {

struct RigProfile {
  std::string name;         ///< [rig] name
  std::string description;  ///< [rig] description
  std::string source;       ///< where it was loaded from ("builtin:default" or a path)
  double period_s = 0.0;    ///< [rig] period_s, the control period Ts [s]
  PlantParams plant;        ///< [plant]
  Limits limits;            ///< [limits]
  /// [sim], optional: how the simulated rig emulates this joint. Without the table, the ideal
  /// rig of the nominal plant (SimConfig::nominal); has_sim says whether the table was there.
  SimConfig sim;
  bool has_sim = false;
  /// [can], optional: how the CAN rig (rigs/can_rig.hpp) reaches this joint's devices;
  /// has_can says whether the table was there. Its bus budget is checked at load.
  CanConfig can;
  bool has_can = false;
};

/// Thrown for any invalid profile; what() names the file and the key, field() the key where one
/// is at fault.
class ProfileError : public FieldError {
 public:
  explicit ProfileError(const std::string& message, std::string field = {})
      : FieldError(std::move(field), message) {}
};

/// Names of the profiles compiled in.
std::vector<std::string> builtin_profiles();

/// Loads a builtin profile by name, or else a TOML file by path.
RigProfile load_profile(const std::string& name_or_path);

/// Parses profile text; `source` names it in errors.
RigProfile parse_profile(const std::string& toml_text, const std::string& source);

}  // namespace jointrig
