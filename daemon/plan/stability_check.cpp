#include "daemon/plan/stability_check.hpp"

#include <charconv>
#include <cmath>
#include <numbers>

#include "rt_core/analysis/frequency_response.hpp"
#include "rt_core/analysis/joint_loop.hpp"
#include "rt_core/analysis/loop_cut.hpp"
#include "rt_core/analysis/margins.hpp"
#include "rt_core/analysis/stability.hpp"

namespace jointrig {

namespace {

using namespace jointrig::analysis;

// The frequency grid of the margins: 0.1 rad/s to Nyquist, 400 points (refined near every
// lightly damped pole and zero by margins()).
constexpr double kGridMin_rad_s = 0.1;
constexpr int kGridPoints = 400;

std::string brief(double x) {
  char buf[32];
  const auto r = std::to_chars(buf, buf + sizeof buf, x, std::chars_format::general, 4);
  return {buf, r.ptr};
}

std::string cut_of(const Diagram& loop) {
  for (const auto& n : loop.nodes()) {
    for (const auto& s : n.outputs) {
      if (s == kLoopFeedback) return s;
    }
  }
  return "iq_ref_A";
}

StabilityReport judge(const ControllerSpec& spec, const PlantParams& nominal,
                      const RigProfile& profile, double ke_ratio) {
  JointLoopOptions o;
  o.ke_ratio = ke_ratio;
  o.delay_periods = profile.delay_periods;
  const double ts = profile.period_s;
  const Diagram loop = joint_loop(spec, nominal, ts, o);
  const PoleReport poles = pole_report(loop.linear_model(ts));
  StabilityReport r;
  r.stable = poles.stable;
  r.marginal = poles.marginal;
  r.max_abs_z = poles.worst;
  r.Ken_Nm_rad = nominal_ke(spec, nominal);
  r.ke_ratio = ke_ratio;
  r.cut = cut_of(loop);
  const std::vector<double> grid =
      logspace(kGridMin_rad_s, std::numbers::pi / ts * (1.0 - 1e-9), kGridPoints);
  const StateSpace l = open_loop(loop, r.cut, ts);
  const PoleReport open = pole_report(l);
  r.open_loop_max_abs_z = open.worst;
  r.open_loop_unstable = !open.stable && !open.marginal;
  const LoopMargins m = margins(l, grid);
  if (m.gain_margin) {
    r.gain_margin_dB = m.gain_margin->margin;
    r.gain_margin_omega_rad_s = m.gain_margin->omega_rad_s;
  }
  if (m.phase_margin) {
    r.phase_margin_deg = m.phase_margin->margin;
    r.phase_margin_omega_rad_s = m.phase_margin->omega_rad_s;
  }
  if (m.smallest_gain_margin) r.smallest_gain_margin_dB = m.smallest_gain_margin->margin;
  if (m.smallest_phase_margin) r.smallest_phase_margin_deg = m.smallest_phase_margin->margin;
  return r;
}

std::string margin_text(const std::optional<double>& value, const std::optional<double>& omega,
                        const std::optional<double>& smallest, const char* name, const char* unit) {
  if (!value) return std::string(name) + " none";
  std::string t =
      std::string(name) + " = " + brief(*value) + " " + unit + " at " + brief(*omega) + " rad/s";
  if (smallest && *smallest != *value) t += " (smallest " + brief(*smallest) + " " + unit + ")";
  return t;
}

}  // namespace

StabilityReport check_stability(const ExperimentPlan& plan, const RigProfile& profile) {
  StabilityReport worst;
  try {
    bool first = true;
    const auto keep_worst = [&](StabilityReport r) {
      if (first || r.max_abs_z > worst.max_abs_z) worst = std::move(r);
      first = false;
    };
    if (plan.points.empty()) {
      // The environment the plan declares (its rig overrides on the profile's [sim] table).
      const SimConfig sim = sim_config_for(plan, profile).effective();
      const double ken = nominal_ke(plan.controller, profile.plant);
      const double contact = sim.environment.Ke_Nm_rad / ken;
      switch (sim.environment.mode) {
        case EnvironmentMode::none:
          keep_worst(judge(plan.controller, profile.plant, profile, 0.0));
          break;
        case EnvironmentMode::bilateral:
          keep_worst(judge(plan.controller, profile.plant, profile, contact));
          break;
        case EnvironmentMode::unilateral:  // in contact, and free after leaving it
          keep_worst(judge(plan.controller, profile.plant, profile, contact));
          keep_worst(judge(plan.controller, profile.plant, profile, 0.0));
          break;
      }
    } else {
      for (const auto& p : plan.points) {
        keep_worst(judge(plan.controller, nominal_for_point(profile.plant, p), profile, 1.0));
      }
    }
  } catch (const std::invalid_argument& e) {
    rethrow_field_error(e);
  }
  const char* verdict = worst.stable ? "stable" : worst.marginal ? "marginal" : "unstable";
  worst.summary = "controller " + plan.controller.type + " is " + verdict + " on profile " +
                  profile.name + "'s discrete model (Ts = " + brief(profile.period_s) +
                  " s, command delay " + std::to_string(profile.delay_periods) + " period" +
                  (profile.delay_periods == 1 ? "" : "s") + ") " +
                  (worst.ke_ratio == 0.0 ? std::string("with a free load (K_e = 0)")
                                         : "at K_e = " + brief(worst.ke_ratio) + " K_en (K_en = " +
                                               brief(worst.Ken_Nm_rad) + " N m/rad)") +
                  ": largest |z| = " + brief(worst.max_abs_z) + "; at " + worst.cut + ": " +
                  margin_text(worst.gain_margin_dB, worst.gain_margin_omega_rad_s,
                              worst.smallest_gain_margin_dB, "GM", "dB") +
                  ", " +
                  margin_text(worst.phase_margin_deg, worst.phase_margin_omega_rad_s,
                              worst.smallest_phase_margin_deg, "PM", "deg");
  return worst;
}

boost::json::object stability_json(const StabilityReport& r, const RigProfile& profile) {
  const auto opt = [](const std::optional<double>& x) {
    return x && std::isfinite(*x) ? boost::json::value(*x) : boost::json::value(nullptr);
  };
  return {{"verdict", r.stable     ? "stable"
                      : r.marginal ? "marginal"
                                   : "unstable"},
          {"max_abs_z", r.max_abs_z},
          {"period_s", profile.period_s},
          {"delay_periods", profile.delay_periods},
          {"Ken_Nm_rad", r.Ken_Nm_rad},
          {"ke_ratio", r.ke_ratio},
          {"cut", r.cut},
          {"open_loop_max_abs_z", r.open_loop_max_abs_z},
          {"gain_margin_dB", opt(r.gain_margin_dB)},
          {"gain_margin_omega_rad_s", opt(r.gain_margin_omega_rad_s)},
          {"phase_margin_deg", opt(r.phase_margin_deg)},
          {"phase_margin_omega_rad_s", opt(r.phase_margin_omega_rad_s)},
          {"smallest_gain_margin_dB", opt(r.smallest_gain_margin_dB)},
          {"smallest_phase_margin_deg", opt(r.smallest_phase_margin_deg)},
          {"summary", r.summary}};
}

}  // namespace jointrig
