#pragma once
// Experiment plans: JSON documents validated against daemon/plan/plan_schema.json (embedded),
// parsed into an immutable ExperimentPlan, and checked against a rig profile before they run.
//
// parse_plan() checks the document (field names, types, ranges, enums: errors name the field
// path, e.g. "reference.amplitude: must be a finite number"); check_plan() then checks what
// needs the profile and the controller registry: the controller type and options, the rig
// overrides, the amplitudes against the profile's limits, and the type's own rules. Both throw
// PlanError, so that a bad plan is rejected before anything runs or is written.

#include <boost/json.hpp>
#include <cstdint>
#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

#include "daemon/plan/expectations.hpp"
#include "rigs/profile/profile.hpp"
#include "rt_core/controllers/controller.hpp"
#include "rt_core/core/field_error.hpp"
#include "rt_core/core/rig.hpp"
#include "rt_core/experiment/frf.hpp"
#include "rt_core/experiment/metrics.hpp"
#include "rt_core/loop/signals.hpp"

namespace jointrig {

/// A bad plan; what() is "<field>: <message>", field() the field path.
class PlanError : public FieldError {
 public:
  PlanError(const std::string& field, const std::string& message)
      : FieldError(field, field + ": " + message) {}
};

enum class ExperimentType : std::uint8_t { step, backdrive, frf, contact, ke_sweep };
std::string_view to_string(ExperimentType t);

/// One rig override: a [sim] key ("environment.Ke_Nm_rad") and its value (rt_core/core/rig.hpp).
using RigOverride = RigSetting;

/// An error from the controller registry or a loader, "field: message", as a PlanError.
[[noreturn]] void rethrow_field_error(const std::invalid_argument& e);

/// One entry of the plan's `expect`: a metric of its type (the schema lists them) and its limits.
struct PlanExpectation {
  std::string metric;
  ExpectLimits limits;
};

struct KeSweepPoint {
  double Ke_Nm_rad = 0.0;   ///< the environment's stiffness
  double Ken_Nm_rad = 0.0;  ///< the stiffness the controller is designed for
};

/// A validated, immutable experiment. Built only by parse_plan(); shared as const.
struct ExperimentPlan {
  ExperimentType type = ExperimentType::step;
  std::string name;
  ControllerSpec controller;
  std::vector<RigOverride> rig;
  bool instability_trip = true;  ///< the supervisor's growing-oscillation trip
  double duration_s = 0.0;
  Signal reference;
  Signal disturbance_Nm;
  Signal excitation_A;
  bool has_reference = false;
  bool has_disturbance = false;
  bool has_excitation = false;
  std::string reference_type;  ///< the reference's "type" in the plan ("step", ...)
  std::size_t decimation = 1;
  std::vector<std::string> channels;  ///< samples.csv columns; empty: all

  // Metric options (those of the plan's type; defaults as documented in the schema).
  std::string step_output;  ///< empty: the controller's controlled quantity
  double step_band = 0.02;
  double step_analysis_delay_s = 0.05;
  double step_smoothing_s = 0.002;
  BackdriveSpec backdrive;  ///< Jl_nominal and excitation_end are filled in at run time
  FrfSpec frf;              ///< nominal is filled in at run time
  ContactSpec contact;      ///< theta_c and Jl_nominal are filled in at run time
  std::vector<KeSweepPoint> points;
  std::vector<PlanExpectation> expect;  ///< in the plan's order

  /// "override_stability": true: run even if the pre-run stability check
  /// (daemon/plan/stability_check.hpp) finds the loop unstable. Only an admin may submit it.
  bool override_stability = false;

  boost::json::value source;  ///< the plan as given
};

/// The plan schema document (daemon/plan/plan_schema.json).
const boost::json::value& plan_schema();

/// Parses and validates plan JSON text. Throws PlanError.
std::shared_ptr<const ExperimentPlan> parse_plan(std::string_view json_text);
std::shared_ptr<const ExperimentPlan> plan_from_json(const boost::json::value& plan);

/// The plan as it runs on `profile`: its controller takes the profile's [design.<type>] options
/// as defaults (rigs/profile/profile.hpp profile_design(); the plan's own options win). Every path
/// that runs or checks a plan on a profile (submit, the daemon's prepare, `jointrig run`) uses it.
std::shared_ptr<const ExperimentPlan> for_profile(const std::shared_ptr<const ExperimentPlan>& plan,
                                                  const RigProfile& profile);

/// Checks a plan against a profile (see above); a controller that the profile's [design]
/// controllers does not list is refused ("controller.type"). Throws PlanError.
void check_plan(const ExperimentPlan& plan, const RigProfile& profile);

/// The profile's simulated rig with the plan's overrides applied. Throws PlanError.
SimConfig sim_config_for(const ExperimentPlan& plan, const RigProfile& profile);

/// The nominal plant a ke_sweep point designs its controller for: K_en = point.Ken_Nm_rad.
PlantParams nominal_for_point(const PlantParams& nominal, const KeSweepPoint& point);

/// The channel a step experiment evaluates: the plan's output, or the controller's controlled
/// quantity from its Design::reference ("tau_s^ref [N m]" -> "tau_s_Nm", ...).
std::string step_output_channel(const ExperimentPlan& plan, const Design& design);

}  // namespace jointrig
