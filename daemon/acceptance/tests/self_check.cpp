// Test 1, the gate: the rig at rest and the torsion torque sensor's zero. The joint unloaded
// (no current, no disturbance torque, the load free), the sensor's mean is its zero offset and
// its spread the noise. The offset is what later tests subtract from tau_s (identified
// "torque_offset_Nm"), as a rig zeroes its sensor before a measurement.
#include "daemon/acceptance/tests/common.hpp"
#include "daemon/acceptance/tests/tests.hpp"

namespace jointrig::acceptance {

namespace {

namespace json = boost::json;
using namespace detail;

class SelfCheck final : public AcceptanceTest {
 public:
  [[nodiscard]] std::string_view name() const override { return "self_check"; }
  [[nodiscard]] bool is_gate() const override { return true; }
  [[nodiscard]] std::vector<MeasurementSpec> measurements() const override {
    return {{"torque_zero_Nm", "N m", "mean torsion torque of the unloaded joint at rest"},
            {"torque_noise_rms_Nm", "N m", "RMS of the torsion torque about its mean at rest"},
            {"current_zero_A", "A", "mean measured current at rest with zero command"}};
  }

  TestOutput run(TestContext& ctx) const override {
    const double duration = setting_or(ctx, "duration_s", 1.0);
    json::object plan = {{"type", "backdrive"},
                         {"name", "acceptance self_check: at rest, unloaded"},
                         {"controller", {{"type", "none"}}},
                         {"duration_s", duration},
                         {"reference", {{"type", "constant"}, {"value", 0.0}}},
                         {"disturbance", {{"type", "constant"}, {"value", 0.0}}}};
    free_load(ctx, plan);
    const ExperimentResult r = run_plan(ctx, plan);
    const Recording& rec = r.runs.front().recording;
    // The first 10 % are left out: a sensor lag settling from its power-up state.
    const auto tau = rec.channel("tau_s_Nm");
    const auto iq = rec.channel("iq_A");
    const std::size_t k0 = tau.size() / 10;
    const double zero = mean(tau.subspan(k0));
    const double noise = rms_about_mean(tau.subspan(k0));
    TestOutput out;
    const std::string how = "over " + std::to_string(tau.size() - k0) + " samples at rest";
    out.measurements = {measured("torque_zero_Nm", "N m", zero, "mean " + how),
                        measured("torque_noise_rms_Nm", "N m", noise, "RMS about the mean " + how),
                        measured("current_zero_A", "A", mean(iq.subspan(k0)), "mean " + how)};
    const std::size_t step = std::max<std::size_t>(1, tau.size() / 2000);
    out.plots.push_back({"self_check",
                         "Torsion torque at rest",
                         "time [s]",
                         "torsion torque tau_s [N m]",
                         {{"tau_s", every(rec.channel("t_s"), step), every(tau, step)}}});
    if (std::isfinite(zero)) out.identified["torque_offset_Nm"] = zero;
    return out;
  }
};

}  // namespace

const AcceptanceTest& self_check_test() {
  static const SelfCheck test;
  return test;
}

}  // namespace jointrig::acceptance
