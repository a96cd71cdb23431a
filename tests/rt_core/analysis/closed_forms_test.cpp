// The generic closed loops (controller diagram as the tick runs it, closed around the linear
// plant, interconnected by Diagram::linear_model) against the dissertation's printed closed
// forms. Each closed form is written out here independently, from the printed formula.

#include <gtest/gtest.h>

#include <complex>
#include <functional>

#include "rigs/profile/profile.hpp"
#include "rt_core/analysis/drivability.hpp"
#include "rt_core/analysis/frequency_response.hpp"
#include "rt_core/analysis/joint_loop.hpp"
#include "rt_core/analysis/loop_cut.hpp"
#include "rt_core/controllers/mnc_stage.hpp"

namespace jointrig::analysis {
namespace {

using cd = std::complex<double>;

const RigProfile& profile() {
  static const RigProfile p = load_profile("default");
  return p;
}

// At least 20 log-spaced frequencies from 1 to 1e4 rad/s, relative error below 1e-6.
void expect_matches(const StateSpace& sys, const std::function<cd(cd)>& closed_form,
                    const char* what) {
  const FrequencyResponse fr(sys);
  for (const double w : logspace(1.0, 1e4, 24)) {
    const cd expected = closed_form(cd(0.0, w));
    const cd got = fr.siso_at(w);
    EXPECT_LT(std::abs(got - expected), 1e-6 * std::abs(expected))
        << what << " at " << w << " rad/s: got " << got << ", closed form " << expected;
  }
}

DrivabilityMatrix free_load_drivability(const ControllerSpec& spec) {
  JointLoopOptions o;
  o.ke_ratio = 0.0;
  return drivability_matrix(joint_loop(spec, profile().plant, profile().period_s, o));
}

Design design_of(const ControllerSpec& spec) {
  return design_controller(spec, profile().plant);
}

Diagram controller_diagram(const ControllerSpec& spec) {
  return make_controller(spec, profile().plant, profile().period_s).diagram();
}

// Replaces an estimate inside a loop by the true quantity, sum of weight * signal over `truth`
// (the "ideal observer" of a closed form's assumptions).
Diagram idealize(const Diagram& loop, const std::string& estimate,
                 const std::vector<std::pair<double, std::string>>& truth) {
  const std::string ideal = estimate + "@ideal";
  Diagram d = reroute(loop, estimate, ideal);
  d.sum(ideal, truth);
  return d;
}

// The chapter 4-5 controllers on an ideal motor-side velocity loop, G_omega_m(s) = 1 (Figs. 4.13,
// 5.2): the controller's own diagram, but its velocity reference "omega_m_ref_rad_s" drives the
// motor velocity directly (a velocity-source two-spring plant), and its LVOB estimate is
// replaced by the true load velocity. Inputs: ref, tau_ext_in_Nm.
Diagram velocity_source_loop(const Diagram& controller, const PlantParams& p, double ke) {
  Diagram d;
  d.input("ref");
  d.input("tau_ext_in_Nm");
  d.gain("zero", 0.0, "ref");
  // States [theta_m, theta_l, omega_l]; inputs [omega_m, tau_ext_in].
  Eigen::MatrixXd a(3, 3), b(3, 2), c(6, 3), dd = Eigen::MatrixXd::Zero(6, 2);
  a << 0, 0, 0, 0, 0, 1, p.Ks_Nm_rad / (p.Rg * p.Jl_kgm2), -(p.Ks_Nm_rad + ke) / p.Jl_kgm2, 0;
  b << 1, 0, 0, 0, 0, -1.0 / p.Jl_kgm2;
  c << p.Ks_Nm_rad / p.Rg, -p.Ks_Nm_rad, 0,  // tau_s
      0, 0, 1,                               // omega_l
      a.row(2),                              // a_l
      1, 0, 0,                               // theta_m
      0, 1, 0,                               // theta_l
      0, 0, 0;                               // omega_m (= input)
  dd.row(2) = b.row(2);
  dd(5, 0) = 1.0;
  d.block("vplant", StateSpace(a, b, c, dd), {"ctrl.omega_m_ref_rad_s", "tau_ext_in_Nm"},
          {"p.tau_s", "p.omega_l", "p.a_l", "p.theta_m", "p.theta_l", "p.omega_m"});
  d.include(controller, "ctrl.",
            {{"ref", "ref"},
             {"theta_m_rad", "p.theta_m"},
             {"omega_m_rad_s", "p.omega_m"},
             {"iq_A", "zero"},
             {"tau_s_Nm", "p.tau_s"},
             {"a_l_rad_s2", "p.a_l"},
             {"theta_l_rad", "p.theta_l"}});
  return idealize(d, "ctrl.omega_l_hat_rad_s", {{1.0, "p.omega_l"}});
}

StateSpace io(const Diagram& d, const std::string& input, const std::string& output) {
  return response(d, input, output);
}

// (2.10)-(2.11): back-forward drivability of the two-inertia system with a DOB (Fig. 2.6).
TEST(ClosedForms, DobBackForwardDrivability_2_10) {
  const PlantParams& p = profile().plant;
  const double g = 500.0;
  const auto gbf = free_load_drivability({"dob", {{"g_dm_rad_s", g}}, {}}).G_bf;
  const double Jm = p.Jm_kgm2, Jl = p.Jl_kgm2, Ks = p.Ks_Nm_rad, Rg = p.Rg, Dm = p.Dm_Nms_rad;
  expect_matches(
      gbf,
      [&](cd s) {
        const cd den = s * s * s + (g + Dm / Jm) * s * s +
                       Ks * (1.0 / (Jm * Rg * Rg) + 1.0 / Jl) * s +
                       Ks / Jl * (g + Dm / Jm);                                    // (2.11)
        return -s / Jl * (s * s + (g + Dm / Jm) * s + Ks / (Jm * Rg * Rg)) / den;  // (2.10)
      },
      "G_bf^DOB");
}

// (2.26): back-forward drivability of the LTC with DOB and LTOB (Fig. 2.8), full dynamics.
TEST(ClosedForms, LtcDobBackForwardDrivability_2_26) {
  const PlantParams& p = profile().plant;
  const ControllerSpec spec{"ltc_dob", {}, {}};
  const Design d = design_of(spec);
  const double g = d.gain("g_dm_rad_s"), gl = d.gain("g_dl_rad_s"), ct = d.gain("C_t_per_kgm2");
  const double Jm = p.Jm_kgm2, Jl = p.Jl_kgm2, Ks = p.Ks_Nm_rad, Rg = p.Rg, Dm = p.Dm_Nms_rad;
  expect_matches(
      free_load_drivability(spec).G_bf,
      [&](cd s) {
        const cd den = s * s * s + (g + Dm / Jm) * s * s +
                       Ks * (1.0 / (Jm * Rg * Rg) + 1.0 / Jl) * s +
                       Ks / Jl * (g + Dm / Jm);  // (2.11)
        const cd l3 = std::pow(s + gl, 3);
        return -(Ks / Jl * ct * gl * gl * gl * (s + g) +
                 s / Jl * (s * s + (g + Dm / Jm) * s + Ks / (Jm * Rg * Rg)) * l3) /
               (l3 * den);  // (2.26)
      },
      "G_bf^LTC");
}

// (3.2)-(3.3): back-forward drivability of the plant normalised by the MNC alone (Fig. 3.2): the
// MNC (3.1) block with i_q^ref = i_q' + tau_dm_hat / K_tn and i_q' = 0.
TEST(ClosedForms, MncBackForwardDrivability_3_2) {
  const PlantParams& p = profile().plant;
  const double g = 628.0;
  Diagram c = controller_skeleton();
  add_mnc_stage(c, p, g, "ref");
  const DrivabilityMatrix m = drivability_matrix(joint_loop(c, p, 0.0));
  const double Jm = p.Jm_kgm2, Jl = p.Jl_kgm2, Ks = p.Ks_Nm_rad, Rg = p.Rg, Dm = p.Dm_Nms_rad;
  expect_matches(
      m.G_bf,
      [&](cd s) {
        const double k = Ks * (1.0 / (Jm * Rg * Rg) + 1.0 / Jl);
        const cd den = s * s * s + (g + Dm / Jm) * s * s + k * s + k * g + Ks * Dm / (Jm * Jl);
        return -1.0 / Jl *
               (s * s * s + (g + Dm / Jm) * s * s + Ks / (Jm * Rg * Rg) * s +
                Ks * g / (Jm * Rg * Rg)) /
               den;  // (3.2), (3.3)
      },
      "G_bf^MNC");
}

// (3.22)-(3.23): back-forward drivability of the TTC with MNC (Fig. 3.4). The closed form takes
// the VDO's estimate as exact (Section 3.2.3: gains designed "assuming that the VDO is able to
// perfectly estimate"), so omega_s_hat is replaced by omega_s = omega_m / R_g - omega_l; the
// MNC keeps its dynamics (g_dm and D_m appear in (3.22)).
TEST(ClosedForms, TtcMncBackForwardDrivability_3_22) {
  const PlantParams& p = profile().plant;
  const ControllerSpec spec{"ttc_mnc", {}, {}};
  const Design d = design_of(spec);
  const double g = d.gain("g_dm_rad_s"), Ki1 = d.gain("K_i1"), Kpt = d.gain("K_pt"),
               fs = d.gain("f_s");
  const Diagram loop =
      idealize(joint_loop(controller_diagram(spec), p, 0.0), "ctrl.omega_s_hat_rad_s",
               {{1.0 / p.Rg, "plant.omega_m_rad_s"}, {-1.0, "plant.omega_l_rad_s"}});
  const double Jm = p.Jm_kgm2, Jl = p.Jl_kgm2, Ks = p.Ks_Nm_rad, Rg = p.Rg, Dm = p.Dm_Nms_rad,
               Kt = p.Kt_Nm_A;
  const double c = Ks * Kt / (Jm * Rg);
  expect_matches(
      drivability_matrix(loop).G_bf,
      [&](cd s) {
        const double n3 = g + Dm / Jm + Kt * fs / (Jm * Rg);
        const double n2 = c * Kpt + Kt * fs * g / (Jm * Rg) + Ks / (Jm * Rg * Rg);
        const double n1 = c * Kpt * g + c * Ki1 + g * Ks / (Jm * Rg * Rg);
        const double n0 = c * Ki1 * g;
        const cd num = std::pow(s, 4) + n3 * s * s * s + n2 * s * s + n1 * s + n0;  // (3.22)
        const cd den =
            std::pow(s, 4) + n3 * s * s * s + (n2 + Ks / Jl) * s * s +
            (c * Kpt * g + c * Ki1 + g * (Ks / Jl + Ks / (Jm * Rg * Rg)) + Ks * Dm / (Jm * Jl)) *
                s +
            n0;  // (3.23)
        return -num / (Jl * den);
      },
      "G_bf^Prop (3.22)");
}

// (2.49), corrected (rt_core/MISPRINTS.md): back-forward drivability of the conventional LTC
// based on RRC (Fig. 2.13) on the plant normalised by an ideal MNC (no g_dm and no D_m in the
// closed form), so the MNC's estimate is replaced by the true motor friction D_m omega_m.
TEST(ClosedForms, RrcLtcBackForwardDrivability_2_49) {
  const PlantParams& p = profile().plant;
  const ControllerSpec spec{"rrc_ltc", {}, {}};
  const Design d = design_of(spec);
  const double al = d.gain("alpha"), Kvf = d.gain("K_vf"), Kpf = d.gain("K_pf"),
               Kif = d.gain("K_if");
  const Diagram loop = idealize(joint_loop(controller_diagram(spec), p, 0.0), "ctrl.tau_dm_hat_Nm",
                                {{p.Dm_Nms_rad, "plant.omega_m_rad_s"}});
  const double Jm = p.Jm_kgm2, Jl = p.Jl_kgm2, Ks = p.Ks_Nm_rad, Rg = p.Rg, Kt = p.Kt_Nm_A;
  const auto gbf = [&](bool printed) {
    return [=](cd s) {
      const cd num = s * s * s + Kt * Kvf * al / Jm * s * s +
                     (Ks * al / (Jm * Rg * Rg) + Ks * Kt * Kpf * al / (Jm * Rg)) * s +
                     Ks * Kt * Kif * al / (Jm * Rg);
      const double a2 = printed ? Kt * Kvf / Jm : Kt * Kvf * al / Jm;  // the misprint
      const cd den = s * s * s + a2 * s * s + (Ks / Jl + Ks * al / (Jm * Rg * Rg)) * s +
                     Ks * Kt * Kvf * al / (Jm * Jl);
      return -num / (Jl * den);
    };
  };
  const StateSpace g = drivability_matrix(loop).G_bf;
  expect_matches(g, gbf(false), "G_bf^Conv (2.49) corrected");
  // As printed, (2.49) is not the loop of Fig. 2.13: off by far more than the tolerance.
  const FrequencyResponse fr(g);
  double worst = 0.0;
  for (const double w : logspace(1.0, 1e4, 24)) {
    worst = std::max(worst, std::abs(fr.siso_at(w) / gbf(true)(cd(0.0, w)) - 1.0));
  }
  EXPECT_GT(worst, 0.1);
}

// (4.19), (4.20), (4.23): command, load-input and back-forward responses of the ERRC LTC with
// K_e = 0 under the ideal assumptions of Section 4.3.5 (G_omega_m = 1, omega_l_hat = omega_l,
// L_trq = 1): errc_ltc's own diagram on a velocity-source plant.
TEST(ClosedForms, ErrcLtcIdealResponses_4_19_to_4_23) {
  const PlantParams& p = profile().plant;
  const ControllerSpec spec{"errc_ltc", {}, {}};
  const Design d = design_of(spec);
  const double beta = d.gain("beta"), Kp = d.gain("Kp"), Ki = d.gain("Ki");
  const double Ks = p.Ks_Nm_rad, Rg = p.Rg, Jl = p.Jl_kgm2;
  const Diagram loop = velocity_source_loop(controller_diagram(spec), p, 0.0);
  const auto den = [&](cd s) {
    return s * s + Ks * beta * Kp / Rg * s + Ks * beta * Ki / Rg + Ks * beta / Jl;
  };
  expect_matches(
      io(loop, "ref", "p.tau_s"), [&](cd s) { return Ks * beta * Ki / Rg / den(s); }, "(4.19)");
  // A load pushed back by tau_l^ext > 0 winds the spring: tau_s > 0, as printed.
  expect_matches(
      io(loop, "tau_ext_in_Nm", "p.tau_s"), [&](cd s) { return Ks * beta / Jl / den(s); },
      "(4.20)");
  expect_matches(
      io(loop, "tau_ext_in_Nm", "p.a_l"),
      [&](cd s) {
        return -1.0 / Jl * (s * s + Ks * beta * Kp / Rg * s + Ks * beta * Ki / Rg) / den(s);
      },
      "(4.23)");
  // (4.21): the static value 1/5 with J_l = J_ln (at 0.01 rad/s; the free load puts a pole-zero
  // pair at the origin, which makes the response ill-conditioned much closer to it).
  const FrequencyResponse ft(io(loop, "ref", "p.tau_s"));
  EXPECT_NEAR(std::abs(ft.siso_at(1e-2)), 0.2, 1e-6);
  // And with the environment, (4.7) with the binomial gains is (4.16): omega_ae^4/(s+omega_ae)^4.
  const double ke = p.Ke_Nm_rad, wae = std::sqrt(ke / Jl);
  const Diagram contact = velocity_source_loop(controller_diagram(spec), p, ke);
  const StateSpace te = io(contact, "ref", "p.tau_s");
  expect_matches(
      te,
      [&](cd s) {
        const double c = Ks * beta / Rg;
        const double wre2 = (ke + beta * Ks) / Jl;
        return c * Ki * (s * s + wae * wae) /
               (std::pow(s, 4) + c * Kp * s * s * s + (wre2 + c * Ki) * s * s +
                c * Kp * wae * wae * s + c * Ki * wae * wae);  // (4.7)
      },
      "(4.7)");
}

// (5.1)-(5.3): force impulse response P_s / P^cmd of the force impulse control (Fig. 5.2, the
// design model: ideal velocity loop and LVOB), with the environment K_e = K_en; and (5.8),
// P_e / P^cmd = omega_ae^4 / (s + omega_ae)^4 with P_e = tau_l^ext / s.
TEST(ClosedForms, ForceImpulseResponse_5_1_to_5_3) {
  const PlantParams& p = profile().plant;
  const ControllerSpec spec{"force_impulse", {}, {}};
  const Design d = design_of(spec);
  const double beta = d.gain("beta"), Kp = d.gain("Kp"), Kv = d.gain("Kv");
  const double Ks = p.Ks_Nm_rad, Rg = p.Rg, Jl = p.Jl_kgm2, ke = p.Ke_Nm_rad;
  const double wae2 = ke / Jl, wre2 = (ke + beta * Ks) / Jl, c = beta * Ks / Rg;
  const Diagram loop = velocity_source_loop(controller_diagram(spec), p, ke);
  const auto den = [&](cd s) {
    return std::pow(s, 4) + c * Kv * s * s * s + (wre2 + c * Kp) * s * s + c * Kv * wae2 * s +
           c * Kp * wae2;  // (5.3)
  };
  expect_matches(
      io(loop, "ref", "ctrl.P_s_Nms"), [&](cd s) { return (s * s + wae2) * c * Kp / den(s); },
      "(5.1)-(5.2)");
  // P_e = tau_l^ext / s = K_e theta_l / s.
  expect_matches(
      io(loop, "ref", "p.theta_l"),
      [&](cd s) {
        return s / ke * std::pow(std::sqrt(wae2), 4) / std::pow(s + std::sqrt(wae2), 4);
      },
      "(5.8)");
}

}  // namespace
}  // namespace jointrig::analysis
