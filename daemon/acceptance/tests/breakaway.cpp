// Test 3: starting torque and back-driving torque. Slow torque ramps, each in its own run from
// rest, in both directions: from the motor side (the motor's current, the load free) and from
// the load side (the disturbance actuator, the motor unpowered). Motion has started when the
// motor's velocity, from its encoder over a 20 ms window, exceeds `motion_velocity_rad_s`
// (0.2 rad/s at the motor by default); the torque then is the starting torque
// (K_t i_q, at the motor) or the back-driving torque (|tau_s| at the gear's output, the
// self-check's zero subtracted), each the mean of the two directions' magnitudes.
#include <cmath>

#include "daemon/acceptance/tests/common.hpp"
#include "daemon/acceptance/tests/tests.hpp"

namespace jointrig::acceptance {

namespace {

namespace json = boost::json;
using namespace detail;

struct Breakaway {
  bool moved = false;
  double torque_Nm = 0.0;
  double t_s = 0.0;
};

class BreakawayTest final : public AcceptanceTest {
 public:
  [[nodiscard]] std::string_view name() const override { return "breakaway"; }
  [[nodiscard]] std::vector<MeasurementSpec> measurements() const override {
    return {{"starting_torque_Nm", "N m", "motor torque at which the joint starts to move"},
            {"backdriving_torque_Nm", "N m",
             "torque at the output at which the joint starts to be back-driven"}};
  }

  TestOutput run(TestContext& ctx) const override {
    const double kt = torque_constant(ctx);
    const double duration = setting_or(ctx, "ramp_s", 2.0);
    const double motor_max = setting_or(ctx, "motor_max_torque_Nm", 0.03);
    const double load_max = setting_or(ctx, "load_max_torque_Nm", 1.5);
    const double threshold = setting_or(ctx, "motion_velocity_rad_s", 0.2);
    TestOutput out;
    Plot plot{"breakaway", "Breakaway ramps", "time [s]", "motor velocity [rad/s]", {}};
    std::vector<Breakaway> motor;
    std::vector<Breakaway> load;
    for (const bool from_load : {false, true}) {
      for (const double sign : {1.0, -1.0}) {
        const double peak = from_load ? load_max : motor_max / kt;
        json::object ramp = {
            {"type", "ramp"}, {"slope_per_s", sign * peak / duration}, {"duration_s", duration}};
        json::object plan = {{"type", "backdrive"},
                             {"name", std::string("acceptance breakaway from the ") +
                                          (from_load ? "load" : "motor")},
                             {"controller", {{"type", "none"}}},
                             {"duration_s", duration},
                             {"reference", {{"type", "constant"}, {"value", 0.0}}},
                             {"disturbance", {{"type", "constant"}, {"value", 0.0}}}};
        plan[from_load ? "disturbance" : "excitation"] = ramp;
        free_load(ctx, plan);
        const ExperimentResult r = run_plan(ctx, plan);
        const Recording& rec = r.runs.front().recording;
        const Breakaway b = detect(ctx, rec, from_load, threshold, kt);
        (from_load ? load : motor).push_back(b);
        const auto th = rec.channel("theta_m_rad");
        const double fs = 1.0 / rec.period_s();
        const std::size_t w = window(fs);
        std::vector<double> t;
        std::vector<double> v;
        for (std::size_t k = w; k < th.size(); k += w / 2) {
          t.push_back(static_cast<double>(k) / fs);
          v.push_back((th[k] - th[k - w]) * fs / static_cast<double>(w));
        }
        plot.series.push_back({std::string(from_load ? "load" : "motor") + (sign > 0 ? " +" : " -"),
                               std::move(t), std::move(v)});
      }
    }
    out.measurements = {summary("starting_torque_Nm", motor, "motor-side ramps (K_t i_q)"),
                        summary("backdriving_torque_Nm", load, "load-side ramps (|tau_s|)")};
    out.plots.push_back(std::move(plot));
    return out;
  }

 private:
  static std::size_t window(double fs) { return std::max<std::size_t>(2, std::lround(0.02 * fs)); }

  static Breakaway detect(const TestContext& ctx, const Recording& rec, bool from_load,
                          double threshold, double kt) {
    const auto th = rec.channel("theta_m_rad");
    const auto iq = rec.channel("iq_A");
    const auto tau = rec.channel("tau_s_Nm");
    const double fs = 1.0 / rec.period_s();
    const std::size_t w = window(fs);
    const double offset = torque_offset(ctx);
    for (std::size_t k = w; k < th.size(); ++k) {
      const double v = (th[k] - th[k - w]) * fs / static_cast<double>(w);
      if (std::abs(v) > threshold) {
        Breakaway b;
        b.moved = true;
        b.t_s = static_cast<double>(k) / fs;
        b.torque_Nm = from_load ? std::abs(mean(tau.subspan(k - w, w)) - offset)
                                : std::abs(kt * mean(iq.subspan(k - w, w)));
        return b;
      }
    }
    return {};
  }

  static Measurement summary(const std::string& name, const std::vector<Breakaway>& b,
                             const std::string& how) {
    for (const auto& x : b) {
      if (!x.moved) return not_measured(name, "N m", "no motion within the ramp (" + how + ")");
    }
    char text[160];
    std::snprintf(text, sizeof text, "%s: +%.4g N m at %.3g s, -%.4g N m at %.3g s", how.c_str(),
                  b[0].torque_Nm, b[0].t_s, b[1].torque_Nm, b[1].t_s);
    return measured(name, "N m", 0.5 * (b[0].torque_Nm + b[1].torque_Nm), text);
  }
};

}  // namespace

const AcceptanceTest& breakaway_test() {
  static const BreakawayTest test;
  return test;
}

}  // namespace jointrig::acceptance
