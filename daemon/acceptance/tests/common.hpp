#pragma once
// What the acceptance tests share: running a plan built as JSON through parse_plan() and
// check_plan() on the test's executor (a trip or an early end is a TestError), reading the
// identified values of earlier tests, small statistics and fits, and plot series.
//
// Sign conventions: rt_core/core/types.hpp. The tests read the torsion torque sensor tau_s (after
// the gear, positive when it accelerates the load positively), the motor and load encoders, the
// measured current i_q, and the disturbance actuator's torque tau_d (positive in the load's
// positive direction, so that a load held at rest has tau_s = -tau_d).

#include <boost/json/object.hpp>
#include <span>
#include <string>
#include <vector>

#include "daemon/acceptance/acceptance_test.hpp"

namespace jointrig::acceptance::detail {

/// Runs `plan` (a plan document; parse_plan() and check_plan() apply) on ctx.executor with every
/// channel kept. Throws TestError when the plan is refused (a defect of the test), the battery
/// was stopped, or any run did not complete (the trip is attached).
ExperimentResult run_plan(const TestContext& ctx, const boost::json::object& plan);

/// The `rig` overrides that free the load on a simulated rig (its environment off): {} on any
/// other rig, whose load is free by construction of the acceptance set-up.
boost::json::object free_load_rig(const TestContext& ctx);
/// Adds free_load_rig(ctx) as the plan's "rig" when it is not empty.
void free_load(const TestContext& ctx, boost::json::object& plan);

/// An earlier test's identified value (TestContext::identified), or `fallback`.
double identified_or(const TestContext& ctx, const char* key, double fallback);
/// The recipe's setting for this test (TestContext::settings), or `fallback`. Throws TestError
/// naming the setting when it is present but not a finite number.
double setting_or(const TestContext& ctx, const char* key, double fallback);
/// The same for a text setting (a controller's name). Throws TestError naming the setting when it
/// is present but not a non-empty string.
std::string text_setting_or(const TestContext& ctx, const char* key, const std::string& fallback);

/// The torque sensor's zero found by the self-check ("torque_offset_Nm"; 0 before it ran).
double torque_offset(const TestContext& ctx);
/// K_t for converting current to torque: the kt test's, else the nominal [plant] one.
double torque_constant(const TestContext& ctx);

double mean(std::span<const double> v);
double rms_about_mean(std::span<const double> v);

/// Least-squares y = a x + b.
struct Line {
  double slope = 0.0;
  double intercept = 0.0;
  bool ok = false;
};
Line fit_line(std::span<const double> x, std::span<const double> y);

/// Every n-th sample of v (for plots).
std::vector<double> every(std::span<const double> v, std::size_t n);

/// The (x, y) series of a recording's channel against time over [from_s, to_s), at most about
/// `points` samples (for plots).
PlotSeries time_series(const std::string& name, std::span<const double> v, double period_s,
                       double from_s, double to_s, std::size_t points = 2000);

Measurement measured(const std::string& name, const std::string& unit, double value,
                     std::string detail);
Measurement not_measured(const std::string& name, const std::string& unit, std::string why);

}  // namespace jointrig::acceptance::detail
