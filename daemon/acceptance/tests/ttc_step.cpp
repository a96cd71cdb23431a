// Test 8: the torsion torque command response of the recipe's controller (TTC, Sections 3.2,
// 3.3; rigs/plans/step.json's 4 N m step on the free load, Figs. 3.7, 3.8). The step starts from
// a preload (preload_Nm, 2 N m from t = 0, balanced by the disturbance actuator's -preload_Nm so
// that the load stays at rest until the step) so that the gear's teeth stay on one flank through
// the step: the response then judges the controller in the gear's working range, while a gap in
// the gear (lost motion) is the torque-twist test's measurement (README.md). The self-check's
// sensor zero is added to the command, so the joint's true torque is commanded.
// From the step experiment's metrics (rt_core/experiment/metrics.hpp, step_metrics(), on
// tau_s): rise time 10 -> 90 %, overshoot, 2 % settling time, and the steady-state error.
#include <cmath>

#include "daemon/acceptance/tests/common.hpp"
#include "daemon/acceptance/tests/tests.hpp"

namespace jointrig::acceptance {

namespace {

namespace json = boost::json;
using namespace detail;

double metric(const json::object& m, const char* key) {
  const auto* v = m.if_contains(key);
  return v != nullptr && v->is_number() ? v->to_number<double>() : NAN;
}

class TtcStep final : public AcceptanceTest {
 public:
  [[nodiscard]] std::string_view name() const override { return "ttc_step"; }
  [[nodiscard]] std::vector<MeasurementSpec> measurements() const override {
    return {{"step_rise_time_s", "s", "rise time 10 -> 90 % of the torque step"},
            {"step_overshoot_pct", "%", "overshoot of tau_s beyond the step's target"},
            {"step_settling_time_s", "s", "time from the step until tau_s stays within 2 %"},
            {"step_error_pct", "%", "steady-state error, in % of the step"}};
  }

  TestOutput run(TestContext& ctx) const override {
    const double amplitude = setting_or(ctx, "amplitude_Nm", 4.0);
    const double preload = setting_or(ctx, "preload_Nm", 2.0);
    const double start = setting_or(ctx, "start_s", 0.15);
    const double duration = setting_or(ctx, "duration_s", 0.4);
    const double offset = torque_offset(ctx);
    json::object plan = {{"type", "step"},
                         {"name", "acceptance ttc_step: torsion torque command step, free load"},
                         {"controller", {{"type", ctx.controller}}},
                         {"duration_s", duration},
                         {"reference",
                          {{"type", "step"},
                           {"amplitude", amplitude},
                           {"start_s", start},
                           {"offset", preload + offset}}},
                         {"disturbance", {{"type", "constant"}, {"value", -preload}}},
                         {"metrics", {{"output", "tau_s_Nm"}}}};
    free_load(ctx, plan);
    const ExperimentResult r = run_plan(ctx, plan);
    const Recording& rec = r.runs.front().recording;
    char how[160];
    std::snprintf(how, sizeof how, "%s, %.3g N m step from %.3g N m at %.3g s",
                  ctx.controller.c_str(), amplitude, preload, start);
    TestOutput out;
    out.measurements = {
        measured("step_rise_time_s", "s", metric(r.metrics, "rise_time_s"), how),
        measured("step_overshoot_pct", "%", metric(r.metrics, "overshoot_pct"), how),
        measured("step_settling_time_s", "s", metric(r.metrics, "settling_time_s"), how),
        measured("step_error_pct", "%", 100.0 * metric(r.metrics, "steady_state_error") / amplitude,
                 how + std::string(", mean of the last 10 %"))};
    const double ts = rec.period_s();
    const double from = std::max(0.0, start - 0.02);
    PlotSeries tau = time_series("tau_s measured", rec.channel("tau_s_Nm"), ts, from, duration);
    for (double& y : tau.y) y -= offset;
    PlotSeries ref = time_series("command", rec.channel("ref"), ts, from, duration);
    for (double& y : ref.y) y -= offset;
    out.plots.push_back({"step",
                         "Torsion torque command response",
                         "time [s]",
                         "torsion torque tau_s [N m]",
                         {std::move(ref), std::move(tau)}});
    return out;
  }
};

}  // namespace

const AcceptanceTest& ttc_step_test() {
  static const TtcStep test;
  return test;
}

}  // namespace jointrig::acceptance
