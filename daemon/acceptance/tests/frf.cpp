// Test 6: the frequency response of the free joint and the two-inertia model fitted to it. The
// frf experiment (rigs/plans/frf.json's plan, 8.7 s): a Schroeder multisine of motor current, the
// H1 estimate of a_m / tau_m with its coherence, and the resonance fit of
// rt_core/experiment/frf.hpp
//   a_m / tau_m = (1/J_m) (s^2 + 2 zeta_a omega_a s + omega_a^2) / (s^2 + 2 zeta_r omega_r s
//                 + omega_r^2)
// identified as in rt_core/experiment/metrics.hpp (identify()), with tau_m = K_t i_q from the kt
// test's K_t. The torsion damping follows from the zeros, D_s = 2 zeta_a omega_a J_L. J_L is the
// whole load side: the load alone (Jl_kgm2 of [sim.plant]) is J_L less the disturbance
// actuator's rotor inertia, the rig's own part ([sim.disturbance] rotor_inertia_kgm2 of the
// profile). The coherence gate: below min_coherence (mean over the fit band) nothing is
// identified.
#include <cmath>

#include "daemon/acceptance/tests/common.hpp"
#include "daemon/acceptance/tests/tests.hpp"
#include "rt_core/experiment/metrics.hpp"

namespace jointrig::acceptance {

namespace {

namespace json = boost::json;
using namespace detail;

class Frf final : public AcceptanceTest {
 public:
  [[nodiscard]] std::string_view name() const override { return "frf"; }
  [[nodiscard]] std::vector<MeasurementSpec> measurements() const override {
    return {{"frf_coherence", "", "mean coherence of the estimate over the fit band"},
            {"omega_a_rad_s", "rad/s", "anti-resonance omega_a"},
            {"omega_r_rad_s", "rad/s", "resonance omega_r"},
            {"jm_kgm2", "kg m^2", "motor-side inertia J_m"},
            {"jl_kgm2", "kg m^2", "load inertia J_l, without the rig's disturbance rotor"},
            {"ks_Nm_rad", "N m/rad", "torsion stiffness K_s"},
            {"ds_Nms_rad", "N m s/rad", "torsion damping D_s"}};
  }

  TestOutput run(TestContext& ctx) const override {
    const double f_min = setting_or(ctx, "f_min_hz", 10.0);
    const double f_max = setting_or(ctx, "f_max_hz", 200.0);
    const double gate = setting_or(ctx, "min_coherence", 0.9);
    const double amplitude = setting_or(ctx, "amplitude_A", 0.3);
    // The gear preloaded (README.md): a motor current i_0 = preload / (R_g K_t) under the
    // excitation, balanced by the disturbance actuator's -preload on the load, so that the teeth
    // stay on one flank and a gap in the gear is not crossed; 0: no preload. Both are ramped in
    // over the first ramp_s (before the record's analysed part begins at 0.5 s): a current step
    // would throw the motor across a gap into the teeth.
    const double ramp_s = 0.3;
    const double preload = setting_or(ctx, "preload_Nm", 10.0);
    const double i0 = preload / (ctx.profile.plant.Rg * torque_constant(ctx));
    // rigs/plans/frf.json's Schroeder multisine for multisine_s (eight of its 1.024 s periods
    // after the start by default), or with multisine_s = 0 a logarithmic sweep over sweep_s:
    // the multisine costs a sine per tone (250) per tick, more than the rest of the battery,
    // the sweep one; but the sweep is less accurate (J_l, K_s +2 %) and through the resonance
    // it trips the torsion torque limit on a joint with backlash.
    const double sweep_s = setting_or(ctx, "sweep_s", 8.0);
    const double multisine_s = setting_or(ctx, "multisine_s", 8.7);
    const bool multisine = multisine_s > 0.0;
    const double start = 0.5;
    const double duration = multisine ? multisine_s : start + sweep_s + 0.2;
    json::object excitation =
        multisine ? json::object{{"type", "multisine"}, {"amplitude", amplitude}, {"f_min_hz", 2.0},
                                 {"f_max_hz", 250.0},   {"period_s", 1.024},      {"start_s", 0.0},
                                 {"offset", 0.0}}
                  : json::object{{"type", "chirp"},      {"amplitude", amplitude},
                                 {"f0_hz", 0.5 * f_min}, {"f1_hz", 1.25 * f_max},
                                 {"start_s", start},     {"duration_s", sweep_s},
                                 {"sweep", "log"}};
    json::object excitation_preloaded = {
        {"type", "sum"},
        {"terms",
         {std::move(excitation),
          {{"type", "ramp"}, {"slope_per_s", i0 / ramp_s}, {"duration_s", ramp_s}}}}};
    const char* window = multisine ? "rectangular" : "hann";
    json::object plan = {
        {"type", "frf"},
        {"name", "acceptance frf: motor current excitation"},
        {"controller", {{"type", "none"}}},
        {"safety", {{"instability_trip", false}}},
        {"duration_s", duration},
        {"reference", {{"type", "constant"}, {"value", 0.0}}},
        {"excitation", std::move(excitation_preloaded)},
        {"disturbance",
         {{"type", "ramp"}, {"slope_per_s", -preload / ramp_s}, {"duration_s", ramp_s}}},
        {"metrics",
         {{"input", "current"},
          {"start_s", start},
          {"f_min_hz", f_min},
          {"f_max_hz", f_max},
          {"segment", 8192},
          {"window", window},
          {"min_coherence", 0.8}}}};
    free_load(ctx, plan);
    const ExperimentResult r = run_plan(ctx, plan);
    const Recording& rec = r.runs.front().recording;
    FrfSpec spec;
    spec.input = FrfInput::current;
    spec.start_s = start;
    spec.f_min_hz = f_min;
    spec.f_max_hz = f_max;
    spec.segment = 8192;
    spec.window = multisine ? SpectralWindow::rectangular : SpectralWindow::hann;
    spec.min_coherence = 0.8;
    spec.nominal = ctx.profile.plant;
    spec.nominal.Kt_Nm_A = torque_constant(ctx);
    FrfMetrics m;
    try {
      m = frf_metrics(rec.channel("iq_A"), rec.channel("theta_m_rad"), 1.0 / rec.period_s(), spec);
    } catch (const std::invalid_argument& e) {
      throw TestError(std::string("frf: ") + e.what());
    }
    TestOutput out;
    out.measurements.push_back(
        measured("frf_coherence", "", m.mean_coherence, "mean over the fit band"));
    const bool gated = !(m.mean_coherence >= gate);
    const std::string why = gated ? "coherence gate: mean coherence below " + std::to_string(gate)
                                  : "the fit found no resonance: " + m.identification_error;
    const double rotor = ctx.profile.sim.disturbance.rotor_inertia_kgm2;
    if (gated || !m.identified) {
      for (const auto& s : measurements()) {
        if (s.name != "frf_coherence")
          out.measurements.push_back(not_measured(s.name, s.unit, why));
      }
    } else {
      const auto& id = m.id;
      const double ds = 2.0 * id.fit.zeta_z * id.omega_a_rad_s * id.Jl_kgm2;
      const std::string how =
          "two-inertia fit over " + std::to_string(f_min) + " ... " + std::to_string(f_max) + " Hz";
      out.measurements.push_back(measured("omega_a_rad_s", "rad/s", id.omega_a_rad_s, how));
      out.measurements.push_back(measured("omega_r_rad_s", "rad/s", id.omega_r_rad_s, how));
      out.measurements.push_back(measured("jm_kgm2", "kg m^2", id.Jm_kgm2, how));
      out.measurements.push_back(
          measured("jl_kgm2", "kg m^2", id.Jl_kgm2 - rotor,
                   how + ", less the disturbance rotor " + std::to_string(rotor) + " kg m^2"));
      out.measurements.push_back(measured("ks_Nm_rad", "N m/rad", id.Ks_Nm_rad, how));
      out.measurements.push_back(measured("ds_Nms_rad", "N m s/rad", ds, how + ", from zeta_a"));
      out.identified["Jm_kgm2"] = id.Jm_kgm2;
      out.identified["Jl_kgm2"] = id.Jl_kgm2 - rotor;
      out.identified["Ks_Nm_rad"] = id.Ks_Nm_rad;
      out.identified["Ds_Nms_rad"] = ds;
    }
    std::vector<double> f;
    std::vector<double> mag;
    std::vector<double> fit;
    std::vector<double> coh;
    for (std::size_t i = 0; i < m.response.h.size(); ++i) {
      const double hz = m.response.frequency_hz[i];
      if (hz < 1.0 || hz > 2.0 * f_max) continue;
      f.push_back(hz);
      mag.push_back(20.0 * std::log10(std::abs(m.response.h[i])));
      coh.push_back(m.response.coherence[i]);
      if (m.identified) {
        fit.push_back(20.0 * std::log10(std::abs(m.id.fit.evaluate(2.0 * M_PI * hz))));
      }
    }
    Plot p{"frf",
           "a_m / tau_m, measured and fitted",
           "frequency [Hz]",
           "magnitude [dB]",
           {{"measured", f, mag}}};
    if (m.identified) p.series.push_back({"two-inertia fit", f, fit});
    out.plots.push_back(std::move(p));
    out.plots.push_back({"frf_coherence",
                         "Coherence of the estimate",
                         "frequency [Hz]",
                         "coherence [1]",
                         {{"coherence", f, coh}}});
    return out;
  }
};

}  // namespace

const AcceptanceTest& frf_test() {
  static const Frf test;
  return test;
}

}  // namespace jointrig::acceptance
