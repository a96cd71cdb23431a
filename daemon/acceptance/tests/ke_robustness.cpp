// Test 10: robustness of the contact controller against the environment's stiffness K_e,
// predicted by the linear analysis (rt_core/analysis, as `jointrig analyze --what margins
// --discrete --plant sim` does, daemon/plan/analysis_document.hpp) on this joint's *identified*
// model: the controller designed for the variant's nominal [plant], closed around the two-inertia
// plant with what tests 2-6 identified (K_t, J_m, D_m, J_l, K_s, D_s; the rig's current loop,
// sensor lags and command delay from the profile's [sim] and [rig]), discretised at the
// profile's period, at K_e = ratio * K_en for ratios log-spaced over [ke_min_ratio,
// ke_max_ratio] (Section 4.5's 0.014 ... 394.8 by default). Over that range:
//   ke_gain_margin_db     the smallest gain margin of the open loop cut at the controller's
//                         loop_feedback (the smallest |margin| of every crossover, margins.hpp);
//   ke_phase_margin_deg   the smallest phase margin;
//   ke_max_abs_z          the largest |z| of the closed loop's poles (< 1: stable).
// The controller is the `controller` setting, force_impulse by default (the one that meets
// environments, test 9): the recipe's free-load controller ttc_mnc is, by the same analysis,
// unstable at every K_e > 0 (rt_core/analysis/README.md), which is not a property of the joint.
// Without an identified J_m, J_l and K_s (the FRF's coherence gate held them back) nothing is
// predicted: the measurements are missing and fail.
#include <cmath>

#include "daemon/acceptance/tests/common.hpp"
#include "daemon/acceptance/tests/tests.hpp"
#include "daemon/plan/analysis_document.hpp"

namespace jointrig::acceptance {

namespace {

namespace json = boost::json;
using namespace detail;

double number_or_nan(const json::object& o, const char* key) {
  const auto* v = o.if_contains(key);
  return v != nullptr && v->is_number() ? v->to_number<double>() : NAN;
}

class KeRobustness final : public AcceptanceTest {
 public:
  [[nodiscard]] std::string_view name() const override { return "ke_robustness"; }
  [[nodiscard]] std::vector<MeasurementSpec> measurements() const override {
    return {{"ke_gain_margin_db", "dB", "smallest gain margin over the K_e range"},
            {"ke_phase_margin_deg", "deg", "smallest phase margin over the K_e range"},
            {"ke_max_abs_z", "", "largest |z| of the closed-loop poles over the K_e range"}};
  }

  TestOutput run(TestContext& ctx) const override {
    const std::string controller = text_setting_or(ctx, "controller", "force_impulse");
    const double lo = setting_or(ctx, "ke_min_ratio", 0.014);
    const double hi = setting_or(ctx, "ke_max_ratio", 394.8);
    const double n_points = setting_or(ctx, "ke_points", 9.0);
    if (!(lo > 0.0) || !(hi >= lo)) {
      throw TestError("settings ke_min_ratio, ke_max_ratio: need 0 < ke_min_ratio <= ke_max_ratio");
    }
    if (!(n_points >= 1.0 && n_points <= 50.0)) {
      throw TestError("setting ke_points: must be 1 ... 50");
    }
    TestOutput out;
    const char* needed[] = {"Jm_kgm2", "Jl_kgm2", "Ks_Nm_rad"};
    for (const char* k : needed) {
      if (!ctx.identified.contains(k)) {
        const std::string why =
            std::string("no identified model: ") + k + " was not identified (frf test)";
        for (const auto& s : measurements())
          out.measurements.push_back(not_measured(s.name, s.unit, why));
        return out;
      }
    }
    // The identified joint as the analysis's "sim" plant: the identified values replace
    // [sim.plant]'s, and no seeded defect is applied on top of them (they are in the values).
    RigProfile joint = ctx.profile;
    SimConfig& sim = joint.sim;
    sim.defects = SimConfig::Defects{};
    sim.plant.Kt_Nm_A = identified_or(ctx, "Kt_Nm_A", sim.plant.Kt_Nm_A);
    sim.plant.Jm_kgm2 = identified_or(ctx, "Jm_kgm2", sim.plant.Jm_kgm2);
    sim.plant.Dm_Nms_rad = identified_or(ctx, "Dm_Nms_rad", sim.plant.Dm_Nms_rad);
    sim.plant.Jl_kgm2 = identified_or(ctx, "Jl_kgm2", sim.plant.Jl_kgm2);
    sim.plant.Ks_Nm_rad = identified_or(ctx, "Ks_Nm_rad", sim.plant.Ks_Nm_rad);
    sim.Ds_Nms_rad = identified_or(ctx, "Ds_Nms_rad", sim.Ds_Nms_rad);
    AnalysisRequest req;
    req.controller.type = controller;
    req.discrete = true;
    req.plant = "sim";
    const int n = static_cast<int>(n_points);
    for (int i = 0; i < n; ++i) {
      const double f = n > 1 ? static_cast<double>(i) / (n - 1) : 0.0;
      req.ke_ratios.push_back(lo * std::pow(hi / lo, f));
    }
    AnalysisResult margins;
    AnalysisResult poles;
    try {
      req.what = "margins";
      margins = analyze(req, joint);
      req.what = "poles";
      poles = analyze(req, joint);
    } catch (const AnalysisError& e) {
      throw TestError(std::string("ke_robustness: the analysis refused: ") + e.what());
    }
    double gm = INFINITY;
    double pm = INFINITY;
    double zmax = 0.0;
    double gm_at = NAN;
    double pm_at = NAN;
    double z_at = NAN;
    PlotSeries gm_series{"smallest gain margin [dB]", {}, {}};
    PlotSeries pm_series{"smallest phase margin [deg]", {}, {}};
    for (const auto& v : margins.document.at("results").as_array()) {
      const auto& o = v.as_object();
      const double r = number_or_nan(o, "ke_ratio");
      const double g = number_or_nan(o, "smallest_gain_margin_dB");
      const double p = number_or_nan(o, "smallest_phase_margin_deg");
      // A loop without a phase crossover has an infinite gain margin (JSON null): no bound.
      if (std::isfinite(g)) {
        gm_series.x.push_back(r);
        gm_series.y.push_back(g);
        if (g < gm) {
          gm = g;
          gm_at = r;
        }
      }
      if (std::isfinite(p)) {
        pm_series.x.push_back(r);
        pm_series.y.push_back(p);
        if (p < pm) {
          pm = p;
          pm_at = r;
        }
      }
    }
    for (const auto& v : poles.document.at("results").as_array()) {
      const auto& o = v.as_object();
      const double z = number_or_nan(o, "max_abs_z");
      if (!std::isfinite(z) || z > zmax) {
        zmax = z;
        z_at = number_or_nan(o, "ke_ratio");
        if (!std::isfinite(z)) break;
      }
    }
    auto where = [&](double at) {
      char s[200];
      std::snprintf(
          s, sizeof s,
          "%s on the identified model, worst at K_e = %.4g K_en (%d ratios, %.3g ... %.3g)",
          controller.c_str(), at, n, lo, hi);
      return std::string(s);
    };
    out.measurements = {measured("ke_gain_margin_db", "dB", gm, where(gm_at)),
                        measured("ke_phase_margin_deg", "deg", pm, where(pm_at)),
                        measured("ke_max_abs_z", "", zmax, where(z_at))};
    out.plots.push_back({"ke_robustness",
                         "Predicted margins over K_e (identified model)",
                         "K_e / K_en [1]",
                         "margin [dB], [deg]",
                         {std::move(gm_series), std::move(pm_series)}});
    return out;
  }
};

}  // namespace

const AcceptanceTest& ke_robustness_test() {
  static const KeRobustness test;
  return test;
}

}  // namespace jointrig::acceptance
