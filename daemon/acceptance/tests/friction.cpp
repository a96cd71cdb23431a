// Test 4: no-load running torque and the friction map. The motor's velocity loop runs the free
// joint through plateaus of constant motor velocity, up and down, in both directions, each
// reached by a ramp. On the last half of each plateau the motor is at constant speed, so (2.9)
// gives the friction torque at the motor
//   tau_f = K_t i_q - tau_s / R_g     (J_m a_m = 0 on average)
// with the kt test's K_t and the self-check's zero of tau_s. Fitted:
//   tau_f(w) = F_c sgn(w) + D_m w               (least squares over |w| >= stribeck_below)
//   Stribeck: the mean excess of |tau_f| over that line at the slowest plateaus (> 0: the
//             friction rises towards standstill).
// Both at the motor side, as [sim.plant] coulomb_Nm and Dm_Nms_rad.
#include <cmath>

#include "daemon/acceptance/tests/common.hpp"
#include "daemon/acceptance/tests/tests.hpp"

namespace jointrig::acceptance {

namespace {

namespace json = boost::json;
using namespace detail;

class Friction final : public AcceptanceTest {
 public:
  [[nodiscard]] std::string_view name() const override { return "friction"; }
  [[nodiscard]] std::vector<MeasurementSpec> measurements() const override {
    return {{"coulomb_Nm", "N m", "Coulomb friction at the motor"},
            {"viscous_Nms_rad", "N m s/rad", "viscous friction at the motor"},
            {"stribeck_Nm", "N m", "excess friction at the slowest plateaus over the fit"},
            {"running_torque_Nm", "N m", "no-load running torque at the fastest plateau"}};
  }

  TestOutput run(TestContext& ctx) const override {
    const double hold = setting_or(ctx, "hold_s", 0.4);
    const double ramp = setting_or(ctx, "ramp_s", 0.1);
    const double top = setting_or(ctx, "max_velocity_rad_s", 80.0);
    const double stribeck_below = setting_or(ctx, "stribeck_below_rad_s", 8.0);
    // Motor velocities: top / 40 ... top, doubling, up and down, then the same negative.
    const std::vector<double> up = {top / 40, top / 16, top / 8, top / 4, top / 2, top};
    std::vector<double> plateaus;
    for (const double sign : {1.0, -1.0}) {
      for (const double v : up) plateaus.push_back(sign * v);
      for (auto it = up.rbegin() + 1; it != up.rend(); ++it) plateaus.push_back(sign * *it);
      plateaus.push_back(0.0);
    }
    json::array segments;
    double level = 0.0;
    for (const double p : plateaus) {
      segments.push_back({{"duration_s", ramp},
                          {"signal",
                           {{"type", "ramp"},
                            {"slope_per_s", (p - level) / ramp},
                            {"offset", level},
                            {"duration_s", ramp}}}});
      segments.push_back({{"duration_s", hold}, {"signal", {{"type", "constant"}, {"value", p}}}});
      level = p;
    }
    const double period = ramp + hold;
    json::object plan = {{"type", "backdrive"},
                         {"name", "acceptance friction: constant-velocity sweep"},
                         {"controller", {{"type", "velocity_pi"}}},
                         {"duration_s", period * static_cast<double>(plateaus.size())},
                         {"reference", {{"type", "sequence"}, {"segments", segments}}},
                         {"disturbance", {{"type", "constant"}, {"value", 0.0}}}};
    free_load(ctx, plan);
    const ExperimentResult r = run_plan(ctx, plan);
    const Recording& rec = r.runs.front().recording;
    const auto iq = rec.channel("iq_A");
    const auto tau = rec.channel("tau_s_Nm");
    const auto th = rec.channel("theta_m_rad");
    const double fs = 1.0 / rec.period_s();
    const double kt = torque_constant(ctx);
    const double offset = torque_offset(ctx);
    const double rg = ctx.profile.plant.Rg;
    std::vector<double> w;
    std::vector<double> f;
    for (std::size_t j = 0; j < plateaus.size(); ++j) {
      if (plateaus[j] == 0.0) continue;
      const double t0 = static_cast<double>(j) * period + ramp + 0.5 * hold;
      const auto k0 = static_cast<std::size_t>(t0 * fs);
      const auto k1 = std::min(iq.size() - 1, static_cast<std::size_t>((j + 1.0) * period * fs));
      if (k1 <= k0 + 1) continue;
      const std::size_t n = k1 - k0;
      w.push_back((th[k1] - th[k0]) * fs / static_cast<double>(n));
      f.push_back(kt * mean(iq.subspan(k0, n)) - (mean(tau.subspan(k0, n)) - offset) / rg);
    }
    // F_c sgn(w) + D w by least squares over the faster plateaus (normal equations, 2 x 2).
    double ss = 0.0;
    double sw = 0.0;
    double sww = 0.0;
    double sf = 0.0;
    double swf = 0.0;
    for (std::size_t i = 0; i < w.size(); ++i) {
      if (std::abs(w[i]) < stribeck_below) continue;
      const double s = w[i] > 0.0 ? 1.0 : -1.0;
      ss += 1.0;
      sw += s * w[i];
      sww += w[i] * w[i];
      sf += s * f[i];
      swf += w[i] * f[i];
    }
    const double det = ss * sww - sw * sw;
    TestOutput out;
    if (!(std::abs(det) > 0.0) || ss < 3) {
      const std::string why = "too few constant-velocity plateaus for the fit";
      for (const auto& m : measurements())
        out.measurements.push_back(not_measured(m.name, m.unit, why));
      return out;
    }
    const double fc = (sf * sww - sw * swf) / det;
    const double d = (ss * swf - sw * sf) / det;
    double excess = 0.0;
    int slow = 0;
    double running = 0.0;
    int fast = 0;
    for (std::size_t i = 0; i < w.size(); ++i) {
      const double aw = std::abs(w[i]);
      if (aw < stribeck_below) {
        excess += std::abs(f[i]) - (fc + d * aw);
        ++slow;
      }
      if (aw > 0.9 * top) {
        running += std::abs(f[i]);
        ++fast;
      }
    }
    char text[120];
    std::snprintf(text, sizeof text, "fit over %d plateaus with |w| >= %.3g rad/s", int(ss),
                  stribeck_below);
    out.measurements = {
        measured("coulomb_Nm", "N m", fc, text), measured("viscous_Nms_rad", "N m s/rad", d, text),
        slow > 0 ? measured("stribeck_Nm", "N m", excess / slow,
                            "mean excess over the fit at " + std::to_string(slow) +
                                " plateaus below the fit band")
                 : not_measured("stribeck_Nm", "N m", "no plateau below the fit band"),
        fast > 0 ? measured("running_torque_Nm", "N m", running / fast,
                            "mean |tau_f| at +-" + std::to_string(top) + " rad/s")
                 : not_measured("running_torque_Nm", "N m", "no fast plateau")};
    std::vector<double> fw;
    std::vector<double> ff;
    for (int i = -100; i <= 100; ++i) {
      const double v = top * i / 100.0;
      if (i == 0) continue;
      fw.push_back(v);
      ff.push_back(fc * (v > 0 ? 1.0 : -1.0) + d * v);
    }
    out.plots.push_back({"friction_map",
                         "Friction at the motor against motor velocity",
                         "motor velocity [rad/s]",
                         "friction torque [N m]",
                         {{"measured", w, f}, {"fit", fw, ff}}});
    out.identified["coulomb_Nm"] = fc;
    out.identified["Dm_Nms_rad"] = d;
    return out;
  }
};

}  // namespace

const AcceptanceTest& friction_test() {
  static const Friction test;
  return test;
}

}  // namespace jointrig::acceptance
