// errc_ltc (Fig. 4.12) against the dissertation: the open loop (4.25)-(4.46), the designed step
// response (4.16), and the identity with force_impulse_ltc (Fig. 5.5).

#include <gtest/gtest.h>

#include <cmath>
#include <complex>

#include "rigs/profile/profile.hpp"
#include "rt_core/controllers/controller.hpp"
#include "rt_core/linear/closed_loop.hpp"
#include "tests/support/closed_loop_sim.hpp"

namespace jointrig {
namespace {

using cd = std::complex<double>;

struct Loop4_25 {
  // The symbols of (4.25)-(4.46).
  double g, Dm, Jm, Kt, Kps, Kis, k1, k2, k3, beta, Kp, Ki, Ks, Rg, Jl, Ke;
  bool printed_d6 = false;  // evaluate (4.29) as printed, with its two misprints

  // G_op(s) = sum n_i s^i / (s^10 + sum d_i s^i), typed from (4.26)-(4.46).
  [[nodiscard]] cd eval(cd s) const {
    const double war2 = (Ke + Ks) / Jl, wae2 = Ke / Jl, wre2 = (Ke + beta * Ks) / Jl;
    const double G = g + Dm / Jm;
    const double dA = Kis + g * Kps + k1 * Kps;                // (4.43)
    const double dB = g * Kis + k1 * Kis + g * k1 * Kps;       // (4.44)
    const double dC = g * k2 * Kis + k3 * Kis + g * k3 * Kps;  // (4.45)
    const double dD = k2 * Kis + g * k2 * Kps + k3 * Kps;      // (4.46)
    const double c = beta * Ks * Kt / (Jm * Rg);
    double d[10] = {};
    d[9] = G + k1 + Kps * Kt / Jm;                                 // (4.26)
    d[8] = G * k1 + c * Kp * Kps + war2 + Kt / Jm * dA - k2 * Ks;  // (4.27)
    d[7] = G * (war2 - k2 * Ks) + k1 * war2 - k3 * Ks + Kt / Jm * dB + Kps * Kt / Jm * war2 -
           k2 * Kps * Ks * Kt / Jm + c * Kp * dA;  // (4.28)
    d[6] = (k1 * war2 - k3 * Ks) * G - k2 * Ks * war2 + wae2 * Kt / Jm * dA + c * Kp * dB +
           (printed_d6 ? Kis : 1.0) * Ks * Kt / (Jm * Jl) * dA +
           (printed_d6 ? 1.0 : -1.0) * Ks * Kt / Jm * dD + g * k1 * Kis * Kt / Jm +
           wae2 * c * Kp * Kps - c * k2 * Kp * Kps * Ks;  // (4.29)
    d[5] = -Ks * war2 * (k2 * G + k3) + Kt / Jm * war2 * dB - Ks * Kt / Jm * dC -
           k2 * Kps * Ks * Kt / Jm * wre2 +
           c * Kp * (g * k1 * Kis + wae2 * dA - Ks * dD);  // (4.30)
    d[4] = -k3 * Ks * G * war2 + g * k1 * Kis * Kt / Jm * war2 - g * k3 * Kis * Ks * Kt / Jm -
           Ks * Kt / Jm * dD * wre2 -
           c * Kp * (wae2 * k2 * Kps * Ks - dB * wae2 + Ks * dC);  // (4.31)
    d[3] = wae2 * c * g * k1 * Kis * Kp - c * g * k3 * Kis * Kp * Ks - wre2 * Ks * Kt / Jm * dC -
           wae2 * c * Ks * Kp * dD;                                        // (4.32)
    d[2] = -wae2 * c * Ks * Kp * dC - wre2 * g * k3 * Kis * Ks * Kt / Jm;  // (4.33)
    d[1] = -wae2 * c * g * k3 * Kis * Kp * Ks;                             // (4.34)
    const double ci = c * Ki;
    const double n[8] = {
        -wae2 * ci * g * k3 * Kis * Ks,                                           // (4.42)
        -wae2 * ci * Ks * dC,                                                     // (4.41)
        wae2 * ci * g * k1 * Kis - ci * g * k3 * Kis * Ks - wae2 * ci * Ks * dD,  // (4.40)
        ci * (wae2 * dB - Ks * dC - wae2 * k2 * Kps * Ks),                        // (4.39)
        ci * (g * k1 * Kis + wae2 * dA - Ks * dD),                                // (4.38)
        ci * (dB + wae2 * Kps - k2 * Kps * Ks),                                   // (4.37)
        ci * dA,                                                                  // (4.36)
        ci * Kps};                                                                // (4.35)
    cd num = 0.0, den = std::pow(s, 10);
    for (int i = 7; i >= 0; --i) num = num * s + n[i];
    for (int i = 1; i <= 9; ++i) den += d[i] * std::pow(s, i);
    return num / den;
  }
};

PlantParams plant() {
  return load_profile("default").plant;
}
constexpr double kTs = 125e-6;

StateSpace plant_with_environment(const PlantParams& p, double ke) {
  PlantModelOptions o;
  o.Ke_Nm_rad = ke;
  return two_inertia_model(p, o);
}

Loop4_25 symbols(const Design& d, const PlantParams& p, double ke) {
  return {d.gain("g_dm_rad_s"),
          p.Dm_Nms_rad,
          p.Jm_kgm2,
          p.Kt_Nm_A,
          d.gain("Kps_A_s_rad"),
          d.gain("Kis_A_rad"),
          d.gain("k1_rad_s"),
          d.gain("k2"),
          d.gain("k3"),
          d.gain("beta"),
          d.gain("Kp"),
          d.gain("Ki"),
          p.Ks_Nm_rad,
          p.Rg,
          p.Jl_kgm2,
          ke};
}

// The diagram that the tick runs, closed around the linear plant, is the loop of (4.25): the
// open loop recovered from the closed one, G_op = G_cl / (1 - G_cl), equals the printed
// polynomials (with (4.29) corrected) at every frequency, for K_e = K_en and K_e = 5 K_en.
TEST(ErrcLtc, OpenLoopIsTheTenthOrderLoopOf4_25) {
  const PlantParams p = plant();
  const Controller c = make_controller({"errc_ltc", {}, {}}, p, kTs);
  for (const double ke : {p.Ke_Nm_rad, 5.0 * p.Ke_Nm_rad}) {
    const StateSpace cl = close_loop(c.diagram(), plant_with_environment(p, ke), {"plant.tau_s_Nm"})
                              .linear_model()
                              .siso(0, 0);
    EXPECT_EQ(cl.states(), 10);
    Loop4_25 printed = symbols(c.design(), p, ke);
    printed.printed_d6 = true;
    const Loop4_25 corrected = symbols(c.design(), p, ke);
    double worst_printed = 0.0;
    for (const double w : {3.0, 30.0, 100.0, 200.0, 400.0, 1000.0, 3000.0, 20000.0}) {
      const cd gcl = cl.frequency_response(w)(0, 0);
      const cd gop = gcl / (1.0 - gcl);
      const cd s(0.0, w);
      EXPECT_LT(std::abs(gop / corrected.eval(s) - 1.0), 1e-7) << "K_e " << ke << ", w " << w;
      worst_printed = std::max(worst_printed, std::abs(gop / printed.eval(s) - 1.0));
    }
    EXPECT_GT(worst_printed, 1e-2) << "(4.29) as printed should not match";
  }
}

// Table 4.2: gain and phase margins of (4.25) under K_e variation (K_en = 2592 in the design).
// They depend on the parts that the dissertation leaves implicit, the LVOB's gains (triple root
// at -g_wl) and zeta (1.0): with these, every row is reproduced. The gain margin is the one the
// table reports, at the phase crossover just below the anti-resonance omega_ae.
TEST(ErrcLtc, ReproducesMarginsOfTable4_2) {
  const PlantParams p = plant();
  const Controller c = make_controller({"errc_ltc", {}, {}}, p, kTs);
  const struct {
    double ke_ratio, gm_dB, pm_deg;
  } table[] = {{0.5, 52.339, 61.594}, {1.0, 46.700, 72.670}, {2.0, 41.465, 79.369},
               {3.0, 38.748, 81.708}, {4.0, 37.063, 82.888}, {5.0, 35.937, 83.597},
               {5.5, 35.511, 83.856}};
  for (const auto& row : table) {
    const double ke = row.ke_ratio * p.Ke_Nm_rad;
    const StateSpace cl = close_loop(c.diagram(), plant_with_environment(p, ke), {"plant.tau_s_Nm"})
                              .linear_model()
                              .siso(0, 0);
    auto gop = [&](double w) {
      const cd g = cl.frequency_response(w)(0, 0);
      return g / (1.0 - g);
    };
    auto bisect = [](auto f, double lo, double hi) {
      for (int i = 0; i < 100; ++i) {
        const double mid = 0.5 * (lo + hi);
        (f(lo) > 0.0) == (f(mid) > 0.0) ? lo = mid : hi = mid;
      }
      return 0.5 * (lo + hi);
    };
    // Gain crossover |G_op| = 1 (scanned on a log grid, then bisected).
    auto log_mag = [&](double w) { return std::log(std::abs(gop(w))); };
    double lo = 1.0;
    while (log_mag(lo * 1.01) > 0.0) lo *= 1.01;
    const double wc = bisect(log_mag, lo, lo * 1.01);
    const double pm = 180.0 + std::arg(gop(wc)) * 180.0 / M_PI;
    // Phase crossover below omega_ae: Im G_op changes sign with Re G_op < 0.
    const double wae = std::sqrt(ke / p.Jl_kgm2);
    auto im = [&](double w) { return gop(w).imag(); };
    double w0 = 0.6 * wae;
    while (!(im(w0) > 0.0) == !(im(w0 * 1.001) > 0.0) || gop(w0).real() > 0.0) w0 *= 1.001;
    const double wp = bisect(im, w0, w0 * 1.001);
    ASSERT_LT(wp, wae);
    const double gm = -20.0 * std::log10(std::abs(gop(wp)));
    EXPECT_NEAR(pm, row.pm_deg, 0.005) << "K_e = " << row.ke_ratio << " K_en";
    EXPECT_NEAR(gm, row.gm_dB, 0.02) << "K_e = " << row.ke_ratio << " K_en";
    std::printf("K_e = %.1f K_en: GM %.3f dB (table %.3f), PM %.3f deg (table %.3f)\n",
                row.ke_ratio, gm, row.gm_dB, pm, row.pm_deg);
  }
}

// (4.16): tau_l^ext / tau_l^cmd = omega_ae^4 / (s + omega_ae)^4 for the binomial design, here
// with every minor loop real (FPIDO, PI velocity control at 1000 rad/s, LVOB at 628 rad/s) and
// the controller stepped at Ts = 125 us against the linear plant with K_e = K_en.
TEST(ErrcLtc, StepResponseFollowsFourthOrderBinomial4_16) {
  const PlantParams p = plant();
  Controller c = make_controller({"errc_ltc", {}, {}}, p, kTs);
  const double tau_cmd = 4.0;  // Section 4.5.1
  const int n = 1600;          // 0.2 s, about 26 / omega_ae
  const auto trace = test::simulate_loop(
      c, plant_with_environment(p, p.Ke_Nm_rad), [&](double) { return tau_cmd; },
      [](double) { return 0.0; }, n);
  const double a = std::sqrt(p.Ke_Nm_rad / p.Jl_kgm2);
  std::vector<double> expected;
  for (const double t : trace.t_s) {
    const double x = a * t;
    expected.push_back(tau_cmd * (1.0 - std::exp(-x) * (1.0 + x + x * x / 2.0 + x * x * x / 6.0)));
  }
  const double e = test::nrmse(trace.channel("tau_ext_Nm"), expected);
  std::printf("errc_ltc step vs (4.16): NRMSE = %.4f %%\n", 100.0 * e);
  EXPECT_LT(e, 0.01);
  EXPECT_NEAR(trace.channel("tau_ext_Nm").back(), tau_cmd, 1e-3 * tau_cmd);
}

// Fig. 5.5 is Fig. 4.12 with the integrator separated: with the binomial ERRC design the two
// controllers command the same current for the same sensor samples.
TEST(ErrcLtc, EqualsForceImpulseLtcForTheSameTorqueCommand) {
  const PlantParams p = plant();
  Controller errc = make_controller({"errc_ltc", {}, {}}, p, kTs);
  Controller fi = make_controller({"force_impulse_ltc", {}, {}}, p, kTs);
  EXPECT_NEAR(errc.design().gain("Kp"), fi.design().gain("Kv"), 1e-12);
  EXPECT_NEAR(errc.design().gain("Ki"), fi.design().gain("Kp"), 1e-9);
  const auto trace = test::simulate_loop(
      errc, plant_with_environment(p, p.Ke_Nm_rad), [](double t) { return t < 0.05 ? 1.0 : 2.0; },
      [](double t) { return t > 0.08 ? 0.5 : 0.0; }, 1200);
  for (std::size_t k = 0; k < trace.t_s.size(); ++k) {
    Sensors s;
    s.theta_m_rad = trace.y[k][0];
    s.omega_m_rad_s = trace.y[k][1];
    s.tau_s_Nm = trace.y[k][3];
    const double ref = trace.t_s[k] < 0.05 ? 1.0 : 2.0;
    EXPECT_NEAR(fi.step(s, ref), trace.iq_ref_A[k], 1e-9 * (1.0 + std::abs(trace.iq_ref_A[k])))
        << k;
  }
}

TEST(ErrcLtc, NamesAreTheAnalysisConvention) {
  const Controller c = make_controller({"errc_ltc", {}, {}}, plant(), kTs);
  for (const char* name :
       {"loop_feedback", "omega_l_hat_rad_s", "tau_dis_hat_Nm", "omega_m_ref_rad_s", "iq_pi_A"}) {
    EXPECT_GE(c.signal_index(name), 0) << name;
  }
  // loop_feedback is a unit copy of tau_s, read by the integral path only.
  const auto* fb = c.diagram().find("sum:loop_feedback");
  ASSERT_NE(fb, nullptr);
  EXPECT_EQ(fb->inputs, std::vector<std::string>{"tau_s_Nm"});
  EXPECT_DOUBLE_EQ(fb->model.D(0, 0), 1.0);
  int readers = 0;
  for (const auto& node : c.diagram().nodes()) {
    for (const auto& in : node.inputs) readers += in == "loop_feedback" ? 1 : 0;
  }
  EXPECT_EQ(readers, 1);
}

TEST(ErrcLtc, OptionsAreCheckedByName) {
  const PlantParams p = plant();
  auto message = [&](std::map<std::string, double> options) {
    try {
      (void)design_controller({"errc_ltc", std::move(options), {}}, p);
    } catch (const std::invalid_argument& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  EXPECT_NE(message({{"g_wl", 600.0}}).find("controller.options.g_wl"), std::string::npos);
  EXPECT_NE(message({{"zeta", -1.0}}).find("zeta"), std::string::npos);
  EXPECT_NE(message({{"gamma2", 0.5}}).find("errc.gamma2"), std::string::npos);
  EXPECT_NE(message({{"Ken_Nm_rad", 0.0}}).find("Ken_Nm_rad"), std::string::npos);
  // --ken changes the design: beta = 4 K_en / K_sn.
  const Design d = design_controller({"errc_ltc", {{"Ken_Nm_rad", 1579.0}}, {}}, p);
  EXPECT_NEAR(d.gain("beta"), 4.0 * 1579.0 / p.Ks_Nm_rad, 1e-12);
}

}  // namespace
}  // namespace jointrig
