#pragma once
// The pre-run stability check: before a plan runs on a rig (submit to jointrigd, `jointrig run`),
// its loop is judged on the rig's discrete model with the rig's delay: the plan's controller
// (with the profile's [design] defaults, daemon/plan/plan.hpp for_profile()) designed for the
// profile's nominal plant, closed around the linear nominal plant with the environment the plan
// declares (its rig overrides on the profile's [sim] table; without that table the nominal
// K_e = K_en): mode none a free load, bilateral its K_e, unilateral both its K_e (in contact)
// and a free load (after leaving it); a ke_sweep at each point's own K_en (the loop as
// designed: K_e away from it is what the sweep measures). ZOH-discretised at the profile's period
// with z^-N on the command path (N = [rig] delay_periods; rt_core/analysis/joint_loop.hpp). A loop
// with a closed-loop pole outside the unit circle is unstable; one on it (an observer's integrator,
// a free load's rigid-body mode) is marginal and passes. The margins at the loop's cut
// (ctrl.loop_feedback, else iq_ref_A) go into the report and the refusal's message.
//
// Off the tick: it runs where a plan is submitted, a few milliseconds per design
// (tests/bench/analysis_bench.cpp, StabilityCheck).

#include <boost/json.hpp>
#include <optional>
#include <string>

#include "daemon/plan/plan.hpp"
#include "rigs/profile/profile.hpp"

namespace jointrig {

struct StabilityReport {
  bool stable = false;
  bool marginal = false;
  double max_abs_z = 0.0;   ///< the largest |z| of the closed-loop poles
  double Ken_Nm_rad = 0.0;  ///< the K_en the controller was designed for (of the worst case)
  double ke_ratio = 0.0;    ///< K_e / K_en of the worst case (0: free load)
  std::string cut;          ///< where the loop was opened for the margins
  double open_loop_max_abs_z = 0.0;  ///< the largest |z| of the open loop at the cut
  /// The open loop at the cut has a pole outside the unit circle (an inner loop is unstable):
  /// its margins alone do not tell the closed loop's stability.
  bool open_loop_unstable = false;
  std::optional<double> gain_margin_dB, gain_margin_omega_rad_s;  ///< headline (lowest crossover)
  std::optional<double> phase_margin_deg, phase_margin_omega_rad_s;  ///< headline
  std::optional<double> smallest_gain_margin_dB, smallest_phase_margin_deg;
  /// One line: the verdict, the model (period, delay), the largest |z| and the margins.
  std::string summary;

  /// Unstable: refuse unless overridden.
  [[nodiscard]] bool refuses() const { return !stable && !marginal; }
};

/// Judges `plan` (bound to `profile` with for_profile() and accepted by check_plan()) on the
/// profile's discrete model with its delay. Throws PlanError only for a controller that cannot
/// be built (check_plan() has refused those already).
StabilityReport check_stability(const ExperimentPlan& plan, const RigProfile& profile);

/// The report as JSON: {"verdict": "stable"|"marginal"|"unstable", "max_abs_z", "period_s",
/// "delay_periods", "Ken_Nm_rad", "ke_ratio", "cut", "open_loop_max_abs_z", "gain_margin_dB", ...,
/// "summary"}.
boost::json::object stability_json(const StabilityReport& report, const RigProfile& profile);

}  // namespace jointrig
