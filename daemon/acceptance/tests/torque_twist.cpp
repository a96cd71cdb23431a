// Test 5: torque-twist on the locked joint. The motor's velocity loop locks the gear's input
// (omega_m^ref = 0) while the disturbance actuator applies a slow triangular torque to the
// output: 0 -> +T_R -> -T_R -> +T_R -> 0, the strain-wave gear catalogues' way of measuring the
// torque-torsion curve (input locked, torque on the output, e.g. Harmonic Drive's CSF/CSG
// catalogues, "Torsional stiffness" and "Hysteresis loss"). The twist is
//   phi = theta_m / R_g - theta_l       (both encoders; tau_s = K_s phi for a linear gear)
// against the torsion torque tau_s (the self-check's zero subtracted), over the closed loop
// after the first loading. From it, with T_1 = t1_fraction T_R and T_2 = t2_fraction T_R:
//   K1, K2, K3: the slopes d tau / d phi over |tau| in [0.03 T_R, T_1], [T_1, T_2], [T_2, T_R],
//               the catalogues' three-line approximation (fitted in each region, both signs,
//               both branches: the mean of the two signs' compliances);
//   lost motion: the mid-curve twist at +0.03 T_R minus that at -0.03 T_R (the catalogues'
//               "torsion angle at +-3 % of rated torque": the gap plus the elastic twist there);
//   hysteresis: the loop's width (unloading minus loading branch) at those torques. The
//               catalogues read the hysteresis loss at zero torque, where a gear with backlash
//               jumps across its gap: read just outside it, the loop's width and the gap are
//               told apart.
#include <cmath>

#include "daemon/acceptance/tests/common.hpp"
#include "daemon/acceptance/tests/tests.hpp"

namespace jointrig::acceptance {

namespace {

namespace json = boost::json;
using namespace detail;

struct Branch {
  std::vector<double> tau;
  std::vector<double> phi;
};

// Mean twist of the branch's samples within +-band of torque t; NaN if none.
double twist_at(const Branch& b, double t, double band) {
  double s = 0.0;
  int n = 0;
  for (std::size_t i = 0; i < b.tau.size(); ++i) {
    if (std::abs(b.tau[i] - t) <= band) {
      s += b.phi[i];
      ++n;
    }
  }
  return n > 0 ? s / n : NAN;
}

// The compliance d phi / d tau of both branches' samples with lo <= sign tau <= hi.
double compliance(const Branch& a, const Branch& b, double lo, double hi, double sign) {
  std::vector<double> x;
  std::vector<double> y;
  for (const Branch* br : {&a, &b}) {
    for (std::size_t i = 0; i < br->tau.size(); ++i) {
      const double t = sign * br->tau[i];
      if (t >= lo && t <= hi) {
        x.push_back(br->tau[i]);
        y.push_back(br->phi[i]);
      }
    }
  }
  const Line l = fit_line(x, y);
  return l.ok ? l.slope : NAN;
}

class TorqueTwist final : public AcceptanceTest {
 public:
  [[nodiscard]] std::string_view name() const override { return "torque_twist"; }
  [[nodiscard]] std::vector<MeasurementSpec> measurements() const override {
    return {{"stiffness_k1_Nm_rad", "N m/rad", "torsional stiffness K1, 3 % T_R to T_1"},
            {"stiffness_k2_Nm_rad", "N m/rad", "torsional stiffness K2, T_1 to T_2"},
            {"stiffness_k3_Nm_rad", "N m/rad", "torsional stiffness K3, T_2 to T_R"},
            {"lost_motion_rad", "rad", "twist between -3 % and +3 % of T_R (mid-curve)"},
            {"hysteresis_rad", "rad", "width of the torque-twist loop at +-3 % of T_R"}};
  }

  TestOutput run(TestContext& ctx) const override {
    const double rated = setting_or(ctx, "rated_torque_Nm", 12.0);
    const double ramp = setting_or(ctx, "ramp_s", 1.0);  // 0 -> T_R
    const double t1 = rated * setting_or(ctx, "t1_fraction", 0.2);
    const double t2 = rated * setting_or(ctx, "t2_fraction", 0.5);
    const double lm = 0.03 * rated;
    const double lead = 0.2;
    auto seg = [](double duration, double offset, double slope) {
      return json::object{{"duration_s", duration},
                          {"signal",
                           {{"type", "ramp"},
                            {"slope_per_s", slope},
                            {"offset", offset},
                            {"duration_s", duration}}}};
    };
    const double s = rated / ramp;
    const json::array segments = {seg(lead, 0.0, 0.0), seg(ramp, 0.0, s), seg(2 * ramp, rated, -s),
                                  seg(2 * ramp, -rated, s), seg(ramp, rated, -s)};
    json::object plan = {{"type", "backdrive"},
                         {"name", "acceptance torque_twist: triangular torque, input locked"},
                         {"controller", {{"type", "velocity_pi"}}},
                         {"duration_s", lead + 6 * ramp},
                         {"reference", {{"type", "constant"}, {"value", 0.0}}},
                         {"disturbance", {{"type", "sequence"}, {"segments", segments}}}};
    free_load(ctx, plan);
    const ExperimentResult r = run_plan(ctx, plan);
    const Recording& rec = r.runs.front().recording;
    const auto tau = rec.channel("tau_s_Nm");
    const auto thm = rec.channel("theta_m_rad");
    const auto thl = rec.channel("theta_l_rad");
    const double fs = 1.0 / rec.period_s();
    const double offset = torque_offset(ctx);
    const double rg = ctx.profile.plant.Rg;
    // tau_s = -tau_d: the disturbance falling from +T_R to -T_R is tau_s rising (loading), and
    // the other way round.
    Branch rising;
    Branch falling;
    auto collect = [&](Branch& b, double from_s, double to_s) {
      const auto k0 = static_cast<std::size_t>(from_s * fs);
      const auto k1 = std::min(tau.size(), static_cast<std::size_t>(to_s * fs));
      for (std::size_t k = k0; k < k1; ++k) {
        b.tau.push_back(tau[k] - offset);
        b.phi.push_back(thm[k] / rg - thl[k]);
      }
    };
    collect(rising, lead + ramp, lead + 3 * ramp);
    collect(falling, lead + 3 * ramp, lead + 5 * ramp);
    const double band = 0.01 * rated;
    auto mid = [&](double t) {
      return 0.5 * (twist_at(rising, t, band) + twist_at(falling, t, band));
    };
    auto stiffness = [&](double lo, double hi) {
      const double c = 0.5 * (compliance(rising, falling, lo, hi, 1.0) +
                              compliance(rising, falling, lo, hi, -1.0));
      return 1.0 / c;
    };
    const double width = 0.5 * ((twist_at(falling, lm, band) - twist_at(rising, lm, band)) +
                                (twist_at(falling, -lm, band) - twist_at(rising, -lm, band)));
    char regions[160];
    std::snprintf(regions, sizeof regions, "T_R %.3g N m, T_1 %.3g N m, T_2 %.3g N m", rated, t1,
                  t2);
    TestOutput out;
    out.measurements = {
        measured("stiffness_k1_Nm_rad", "N m/rad", stiffness(lm, t1), regions),
        measured("stiffness_k2_Nm_rad", "N m/rad", stiffness(t1, t2), regions),
        measured("stiffness_k3_Nm_rad", "N m/rad", stiffness(t2, rated), regions),
        measured("lost_motion_rad", "rad", mid(lm) - mid(-lm), "mid-curve twist at +-3 % T_R"),
        measured("hysteresis_rad", "rad", std::abs(width), "loop width at +-3 % T_R")};
    Branch loop;
    collect(loop, lead, lead + 6 * ramp);
    const std::size_t step = std::max<std::size_t>(1, loop.tau.size() / 3000);
    out.plots.push_back({"torque_twist",
                         "Torque-twist loop, input locked",
                         "twist theta_m/R_g - theta_l [rad]",
                         "torsion torque tau_s [N m]",
                         {{"loop", every(loop.phi, step), every(loop.tau, step)}}});
    return out;
  }
};

}  // namespace

const AcceptanceTest& torque_twist_test() {
  static const TorqueTwist test;
  return test;
}

}  // namespace jointrig::acceptance
