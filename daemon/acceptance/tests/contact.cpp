// Test 9: force-impulse contact (Chapter 5; rigs/plans/contact.json, Figs. 5.7, 5.9). The
// force-impulse controller (`controller` setting, default force_impulse, Fig. 5.3) holds the
// torsion force impulse command at P^cmd = 0 while the disturbance actuator pushes the free load
// (3 N m for 50 ms) into an environment at theta_c: on a simulated rig a unilateral wall
// (rig.environment), on a real rig the set-up's block at the setting theta_c_rad. Stable contact
// is a dead stop without bouncing: after the first contact the load must not leave the
// environment again (contact_metrics(), rt_core/experiment/metrics.hpp, with 2e-5 rad of
// hysteresis). The self-check's sensor zero would integrate into P_s as a drift of 0.5 N m s per
// second for a 0.5 N m offset, so the command is the ramp P^cmd = tau_offset t that cancels it.
//   contact_bounces         contacts after the first (0 for a stable contact);
//   peak_contact_torque_Nm  max |tau_s| from the first contact on.
#include <cmath>

#include "daemon/acceptance/tests/common.hpp"
#include "daemon/acceptance/tests/tests.hpp"
#include "rt_core/experiment/metrics.hpp"

namespace jointrig::acceptance {

namespace {

namespace json = boost::json;
using namespace detail;

class Contact final : public AcceptanceTest {
 public:
  [[nodiscard]] std::string_view name() const override { return "contact"; }
  [[nodiscard]] std::vector<MeasurementSpec> measurements() const override {
    return {{"contact_bounces", "", "contacts with the environment after the first"},
            {"peak_contact_torque_Nm", "N m", "max |tau_s| from the first contact on"}};
  }

  TestOutput run(TestContext& ctx) const override {
    const std::string controller = text_setting_or(ctx, "controller", "force_impulse");
    const double push = setting_or(ctx, "push_Nm", 3.0);
    const double width = setting_or(ctx, "push_s", 0.05);
    const double theta_c = setting_or(ctx, "theta_c_rad", 0.02);
    const double duration = setting_or(ctx, "duration_s", 3.0);
    const double offset = torque_offset(ctx);
    json::object plan = {
        {"type", "contact"},
        {"name", "acceptance contact: a push into the environment, P^cmd = 0"},
        {"controller", {{"type", controller}}},
        {"duration_s", duration},
        {"reference",
         {{"type", "ramp"}, {"slope_per_s", offset}, {"start_s", 0.0}, {"duration_s", duration}}},
        {"disturbance",
         {{"type", "pulse"}, {"amplitude", push}, {"start_s", 0.2}, {"width_s", width}}},
        {"metrics", {{"rest_velocity_rad_s", 0.01}}}};
    if (ctx.executor.rig().can_run_fast()) {
      plan["rig"] = {{"environment", {{"mode", "unilateral"}, {"theta_c_rad", theta_c}}}};
    }
    const ExperimentResult r = run_plan(ctx, plan);
    const Recording& rec = r.runs.front().recording;
    ContactSpec spec;
    spec.theta_c_rad = theta_c;
    spec.Jl_nominal_kgm2 = ctx.profile.plant.Jl_kgm2;
    ContactMetrics m;
    const auto tau = rec.channel("tau_s_Nm");
    std::vector<double> tau_true(tau.begin(), tau.end());
    for (double& t : tau_true) t -= offset;
    try {
      m = contact_metrics(rec.channel("theta_l_rad"), tau_true, rec.channel("a_l_rad_s2"),
                          1.0 / rec.period_s(), spec);
    } catch (const std::invalid_argument& e) {
      throw TestError(std::string("contact: ") + e.what());
    }
    TestOutput out;
    char how[160];
    std::snprintf(how, sizeof how, "%s, %.3g N m push for %.3g s into theta_c = %.3g rad",
                  controller.c_str(), push, width, theta_c);
    if (m.contacts == 0) {
      const std::string why = std::string(how) + ": the load never reached the environment";
      out.measurements = {not_measured("contact_bounces", "", why),
                          not_measured("peak_contact_torque_Nm", "N m", why)};
    } else {
      char rest[400];
      std::snprintf(rest, sizeof rest, "%.200s; restitution %.3g, at rest after %.3g s", how,
                    m.restitution, m.time_to_rest_s);
      out.measurements = {measured("contact_bounces", "", m.bounces, rest),
                          measured("peak_contact_torque_Nm", "N m", m.impact_torque_Nm, how)};
    }
    const double ts = rec.period_s();
    const double to = std::min(duration, 1.2);
    PlotSeries angle = time_series("theta_l", rec.channel("theta_l_rad"), ts, 0.0, to);
    for (double& y : angle.y) y *= 1000.0;
    PlotSeries wall{"theta_c", {0.0, to}, {1000.0 * theta_c, 1000.0 * theta_c}};
    out.plots.push_back({"contact",
                         "Contact: load angle",
                         "time [s]",
                         "load angle theta_l [mrad]",
                         {std::move(angle), std::move(wall)}});
    out.plots.push_back({"contact_torque",
                         "Contact: torsion torque",
                         "time [s]",
                         "torsion torque tau_s [N m]",
                         {time_series("tau_s", tau_true, ts, 0.0, to)}});
    return out;
  }
};

}  // namespace

const AcceptanceTest& contact_test() {
  static const Contact test;
  return test;
}

}  // namespace jointrig::acceptance
