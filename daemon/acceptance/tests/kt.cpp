// Test 2: the torque constant K_t, current against the torsion torque sensor. The motor's
// velocity loop holds the joint still (omega_m^ref = 0) while the disturbance actuator loads it
// with a staircase of torques, both directions. At the end of each step both sides are at rest,
// so the gear passes the whole torque: tau_s = -tau_d and, from (2.9) with omega_m = 0,
//   R_g K_t i_q = tau_s   (+ the friction at rest, which the line's intercept takes).
// K_t is the slope of tau_s against i_q over the steps divided by R_g. The sensor's zero found by
// the self-check is subtracted from tau_s.
#include <cmath>

#include "daemon/acceptance/tests/common.hpp"
#include "daemon/acceptance/tests/tests.hpp"

namespace jointrig::acceptance {

namespace {

namespace json = boost::json;
using namespace detail;

class Kt final : public AcceptanceTest {
 public:
  [[nodiscard]] std::string_view name() const override { return "kt"; }
  [[nodiscard]] std::vector<MeasurementSpec> measurements() const override {
    return {{"kt_Nm_A", "N m/A", "torque constant: slope of tau_s / R_g against i_q at rest"},
            {"kt_deviation_pct", "%", "K_t against the nominal [plant] Kt_Nm_A"},
            {"kt_nonlinearity_pct", "%",
             "largest deviation of a step from the line, in % of the largest torque"}};
  }

  TestOutput run(TestContext& ctx) const override {
    const double top = setting_or(ctx, "max_torque_Nm", 12.0);
    const double hold = setting_or(ctx, "hold_s", 0.4);
    const int steps = 3;
    std::vector<double> levels;
    for (int i = 1; i <= steps; ++i) levels.push_back(top * i / steps);
    for (int i = steps - 1; i >= -steps; --i) levels.push_back(top * i / steps);
    for (int i = -steps + 1; i <= 0; ++i) levels.push_back(top * i / steps);
    json::array segments;
    segments.push_back({{"duration_s", hold}, {"signal", {{"type", "constant"}, {"value", 0.0}}}});
    for (const double l : levels) {
      segments.push_back({{"duration_s", hold}, {"signal", {{"type", "constant"}, {"value", l}}}});
    }
    const double duration = hold * static_cast<double>(levels.size() + 1);
    json::object plan = {{"type", "backdrive"},
                         {"name", "acceptance kt: torque staircase on the held joint"},
                         {"controller", {{"type", "velocity_pi"}}},
                         {"duration_s", duration},
                         {"reference", {{"type", "constant"}, {"value", 0.0}}},
                         {"disturbance", {{"type", "sequence"}, {"segments", segments}}}};
    free_load(ctx, plan);
    const ExperimentResult r = run_plan(ctx, plan);
    const Recording& rec = r.runs.front().recording;
    const auto iq = rec.channel("iq_A");
    const auto tau = rec.channel("tau_s_Nm");
    const double fs = 1.0 / rec.period_s();
    const double offset = torque_offset(ctx);
    std::vector<double> currents;
    std::vector<double> torques;
    for (std::size_t j = 1; j <= levels.size(); ++j) {
      // The last 40 % of each step, when the joint has come to rest.
      const auto k0 = static_cast<std::size_t>((static_cast<double>(j) + 0.6) * hold * fs);
      const auto k1 = std::min(iq.size(), static_cast<std::size_t>((j + 1.0) * hold * fs));
      if (k1 <= k0) break;
      currents.push_back(mean(iq.subspan(k0, k1 - k0)));
      torques.push_back(mean(tau.subspan(k0, k1 - k0)) - offset);
    }
    TestOutput out;
    const Line line = fit_line(currents, torques);
    const double rg = ctx.profile.plant.Rg;
    if (!line.ok || !(line.slope > 0.0)) {
      const std::string why = "no torque against current: the steps gave no slope";
      out.measurements = {not_measured("kt_Nm_A", "N m/A", why),
                          not_measured("kt_deviation_pct", "%", why),
                          not_measured("kt_nonlinearity_pct", "%", why)};
      return out;
    }
    const double kt = line.slope / rg;
    double worst = 0.0;
    double peak = 0.0;
    for (std::size_t i = 0; i < currents.size(); ++i) {
      worst = std::max(worst, std::abs(torques[i] - (line.slope * currents[i] + line.intercept)));
      peak = std::max(peak, std::abs(torques[i]));
    }
    const std::string how = "slope of tau_s / R_g against i_q over " +
                            std::to_string(currents.size()) + " steps at rest";
    out.measurements = {
        measured("kt_Nm_A", "N m/A", kt, how),
        measured("kt_deviation_pct", "%", 100.0 * (kt / ctx.profile.plant.Kt_Nm_A - 1.0),
                 "against the nominal " + std::to_string(ctx.profile.plant.Kt_Nm_A) + " N m/A"),
        measured("kt_nonlinearity_pct", "%", peak > 0.0 ? 100.0 * worst / peak : NAN,
                 "largest step off the line over the largest torque")};
    std::vector<double> fitted;
    fitted.reserve(currents.size());
    for (const double i : currents) fitted.push_back(line.slope * i + line.intercept);
    out.plots.push_back({"kt",
                         "Torsion torque against current at rest",
                         "current i_q [A]",
                         "torsion torque tau_s [N m]",
                         {{"steps", currents, torques}, {"fit", currents, fitted}}});
    out.identified["Kt_Nm_A"] = kt;
    return out;
  }
};

}  // namespace

const AcceptanceTest& kt_test() {
  static const Kt test;
  return test;
}

}  // namespace jointrig::acceptance
