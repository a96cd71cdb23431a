#pragma once
// Rig profiles: TOML files under rigs/profiles/, compiled into the binaries so that a profile
// can be named ("default", "printed") from anywhere, or loaded from a path.
// Every key is checked: a missing, negative or non-finite value, or an unknown key, is an error
// that names the key and the file.

#include <cstdint>
#include <map>
#include <stdexcept>
#include <string>
#include <vector>

#include "rigs/can/can_config.hpp"
#include "rigs/sim/sim_config.hpp"
#include "rt_core/controllers/controller.hpp"
#include "rt_core/core/field_error.hpp"
#include "rt_core/core/limits.hpp"
#include "rt_core/core/plant_params.hpp"

namespace jointrig {

/// [timing], optional: above these a run's timing is reported degraded (a warning on the run,
/// web/API.md's RunWarning). A warning, not a failure: a simulated rig's samples do not depend on
/// timing, and on a real rig the supervisor trips on what late ticks cause.
struct TimingThresholds {
  double warn_worst_wakeup_s = 0.0;  ///< worst wake-up latency; default: the control period [s]
  std::uint64_t warn_overruns = 0;   ///< overruns tolerated (default 0: any overrun warns)
};

struct RigProfile {
  std::string name;         ///< [rig] name
  std::string description;  ///< [rig] description
  std::string source;       ///< where it was loaded from ("builtin:default" or a path)
  double period_s = 0.0;    ///< [rig] period_s, the control period Ts [s]
  /// [rig] delay_periods, optional (default 0): the rig's transport and computation delay N in
  /// control periods, from the tick that computes a command to the tick from which the actuator
  /// applies it (a drive that applies its target at the next SYNC: 1). The discrete analysis
  /// puts z^-N on the command path, the pre-run stability check judges every plan's loop with
  /// it, and the simulated rig holds its commands back by N periods, so that all three see the
  /// same loop. At most kMaxDelayPeriods.
  int delay_periods = 0;
  /// [design] controllers, optional: the controllers this rig allows (empty: every one). A plan
  /// or analysis of another is refused, naming the profile.
  std::vector<std::string> allowed_controllers;
  /// [design.<controller>], optional: design options chosen for this rig's period and delay,
  /// the defaults of every controller of that type built on this profile (a plan's or command's
  /// own options override them key by key; its poles_rad_s replace the profile's). Keys are
  /// those of the controller's options, plus poles_rad_s = [...]; checked at load by designing
  /// the controller with them.
  std::map<std::string, ControllerSpec> design;
  PlantParams plant;  ///< [plant]
  Limits limits;      ///< [limits]
  /// [sim], optional: how the simulated rig emulates this joint. Without the table, the ideal
  /// rig of the nominal plant (SimConfig::nominal); has_sim says whether the table was there.
  SimConfig sim;
  bool has_sim = false;
  TimingThresholds timing;  ///< [timing]
  /// [can], optional: how the CAN rig (rigs/can/can_rig.hpp) reaches this joint's devices;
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

/// Upper bound of [rig] delay_periods (the simulated rig's command FIFO is this long).
inline constexpr int kMaxDelayPeriods = kMaxSimDelayPeriods;

/// `given` with the profile's [design.<type>] options as defaults: each of the profile's
/// options that `given` does not set, and its poles if `given` has none. Does not check.
ControllerSpec profile_design(const RigProfile& profile, const ControllerSpec& given);

/// Throws ProfileError with field `field` if the profile's [design] controllers does not list
/// `type` (an empty list allows every controller).
void require_allowed(const RigProfile& profile, const std::string& type, const std::string& field);

/// Names of the profiles compiled in.
std::vector<std::string> builtin_profiles();

/// Loads a builtin profile by name, or else a TOML file by path.
RigProfile load_profile(const std::string& name_or_path);

/// The TOML text of a builtin profile by name, or else of a file by path (what load_profile()
/// parses). Throws ProfileError as load_profile() does.
std::string profile_text(const std::string& name_or_path);

/// Parses profile text; `source` names it in errors.
RigProfile parse_profile(const std::string& toml_text, const std::string& source);

}  // namespace jointrig
