// Test 7: back-forward drivability of the recipe's controller (Sections 2.3, 3.3). The
// disturbance actuator pushes the free load with a short torque pulse (rigs/plans/backdrive.json's
// 5 N m for 10 ms) while the joint's controller holds its torque command. The gear is preloaded:
// the controller holds tau_s = preload_Nm (3 N m) and the disturbance actuator balances it with
// -preload_Nm, so the load is at rest with the teeth on one flank, and the push (towards negative
// load angles) loads that flank further; a gap in the gear (lost motion, the torque-twist test's
// measurement) is then not crossed and the estimate judges the controller (README.md). The
// self-check's sensor zero is added to the command, so that a sensor offset does not drive the
// load. The estimate starts 50 ms before the push (the start transient left out) with the preload
// taken off tau_d. It is the back-forward drivability
//   G_bf = a_l / tau_l^ext,   tau_l^ext = -tau_d   (rt_core/experiment/metrics.hpp)
// whose ideal is 1/J_ln (2.8): a joint that the controller makes ideally back-drivable answers an
// external torque as its bare load inertia does. The dissertation judges a controller by how
// closely |G_bf| follows 20 log10(1/J_ln) (Figs. 2.7, 3.5):
//   gbf_low_db          the mean of 20 log10(|G_bf| J_ln) over the low band (0.5 ... 2 Hz):
//                       0 dB is ideal; a controller that does not hide the motor side's inertia
//                       or friction shows it there (negative);
//   gbf_peak_db         the largest of 20 log10(|G_bf| J_ln) up to max_hz (the resonance the
//                       controller leaves, 2.3 dB nominal).
// What the judgement leaves out, and why (README.md): the residual vibration after the push and
// the impact torque depend on the gear's own mechanics as much as on the controller; and at zero
// torque, without the preload, a joint with backlash rattles through its gap when pushed.
#include <cmath>

#include "daemon/acceptance/tests/common.hpp"
#include "daemon/acceptance/tests/tests.hpp"
#include "rt_core/experiment/metrics.hpp"

namespace jointrig::acceptance {

namespace {

namespace json = boost::json;
using namespace detail;

class Drivability final : public AcceptanceTest {
 public:
  [[nodiscard]] std::string_view name() const override { return "drivability"; }
  [[nodiscard]] std::vector<MeasurementSpec> measurements() const override {
    return {{"gbf_low_db", "dB", "|G_bf| J_ln over the low band (0 dB: the ideal 1/J_ln)"},
            {"gbf_peak_db", "dB", "largest |G_bf| J_ln up to max_hz (the resonance left)"}};
  }

  TestOutput run(TestContext& ctx) const override {
    const double push = setting_or(ctx, "push_Nm", 5.0);
    const double width = setting_or(ctx, "push_s", 0.01);
    const double record = setting_or(ctx, "duration_s", 2.0);
    const double preload = setting_or(ctx, "preload_Nm", 3.0);
    const double low_min = setting_or(ctx, "low_min_hz", 0.5);
    const double low_max = setting_or(ctx, "low_max_hz", 2.0);
    const double max_hz = setting_or(ctx, "max_hz", 80.0);
    const double start = 0.3;  // the push; the estimate's record begins 50 ms before it
    const double from = start - 0.05;
    json::object plan = {
        {"type", "backdrive"},
        {"name", "acceptance drivability: a torque push on the preloaded load"},
        {"controller", {{"type", ctx.controller}}},
        {"duration_s", from + record},
        {"reference", {{"type", "constant"}, {"value", preload + torque_offset(ctx)}}},
        {"disturbance",
         {{"type", "pulse"},
          {"amplitude", -push},
          {"start_s", start},
          {"width_s", width},
          {"offset", -preload}}},
        {"metrics",
         {{"low_min_hz", low_min},
          {"low_max_hz", low_max},
          {"max_hz", max_hz},
          {"residual_delay_s", 0.03},
          {"residual_window_s", 0.25}}}};
    free_load(ctx, plan);
    const ExperimentResult r = run_plan(ctx, plan);
    const Recording& rec = r.runs.front().recording;
    BackdriveSpec spec;
    spec.Jl_nominal_kgm2 = ctx.profile.plant.Jl_kgm2;
    spec.low_min_hz = low_min;
    spec.low_max_hz = low_max;
    spec.max_hz = max_hz;
    spec.excitation_start_s = start - from;
    spec.excitation_end_s = start - from + width;
    spec.residual_delay_s = 0.03;
    const auto k0 = std::min(rec.rows(), static_cast<std::size_t>(from / rec.period_s()));
    const auto a_l = rec.channel("a_l_rad_s2").subspan(k0);
    const auto tau_s = rec.channel("tau_s_Nm").subspan(k0);
    std::vector<double> tau_d(rec.channel("tau_d_Nm").subspan(k0).begin(),
                              rec.channel("tau_d_Nm").subspan(k0).end());
    for (double& t : tau_d) t += preload;
    BackdriveMetrics m;
    try {
      m = backdrive_metrics(a_l, tau_d, tau_s, 1.0 / rec.period_s(), spec);
    } catch (const std::invalid_argument& e) {
      throw TestError(std::string("drivability: ") + e.what());
    }
    char band[120];
    std::snprintf(band, sizeof band, "%s, mean over %.3g ... %.3g Hz", ctx.controller.c_str(),
                  low_min, low_max);
    char peak[120];
    std::snprintf(peak, sizeof peak, "%s, at %.4g rad/s (search up to %.3g Hz)",
                  ctx.controller.c_str(), m.resonance_frequency_rad_s, max_hz);
    TestOutput out;
    out.measurements = {measured("gbf_low_db", "dB", m.gbf_low_db, band),
                        measured("gbf_peak_db", "dB", m.resonance_peak_db, peak)};
    PlotSeries measured_gbf{"|G_bf| measured", {}, {}};
    PlotSeries ideal{"ideal 1/J_ln", {}, {}};
    const double ideal_db = 20.0 * std::log10(1.0 / spec.Jl_nominal_kgm2);
    for (std::size_t i = 0; i < m.gbf.h.size(); ++i) {
      const double hz = m.gbf.frequency_hz[i];
      if (hz < 0.25 || hz > 2.0 * max_hz) continue;
      measured_gbf.x.push_back(hz);
      measured_gbf.y.push_back(20.0 * std::log10(std::abs(m.gbf.h[i])));
      ideal.x.push_back(hz);
      ideal.y.push_back(ideal_db);
    }
    out.plots.push_back({"drivability",
                         "Back-forward drivability G_bf = a_l / tau_l^ext",
                         "frequency [Hz]",
                         "magnitude [dB re 1/(kg m^2)]",
                         {std::move(measured_gbf), std::move(ideal)}});
    return out;
  }
};

}  // namespace

const AcceptanceTest& drivability_test() {
  static const Drivability test;
  return test;
}

}  // namespace jointrig::acceptance
