// The ttc_mnc controller (Fig. 3.4) against the closed forms (3.12), (3.13) with (A.4) (the real
// VDO), and (3.13) as printed (the true omega_s where the VDO's estimate goes), built here from
// the printed coefficient formulas (3.14)-(3.17) and the designed gains.

#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <map>
#include <string>
#include <vector>

#include "rigs/profile/profile.hpp"
#include "rt_core/controllers/controller.hpp"
#include "rt_core/linear/closed_loop.hpp"
#include "rt_core/linear/plant_model.hpp"
#include "tests/support/closed_loop_sim.hpp"
#include "tests/support/controller_probe.hpp"
#include "tests/support/diagram_tools.hpp"
#include "tests/support/transfer_function.hpp"

namespace jointrig {
namespace {

constexpr double kTs = 125e-6;

PlantParams nominal() {
  return load_profile("default").plant;
}

struct ClosedForms {
  test::TransferFunction g_tau;    // (3.12)
  test::TransferFunction g_d;      // (3.13), ideal VDO
  test::TransferFunction g_d_vdo;  // (3.13) with the VDO error (A.4)
  test::TransferFunction g_op;     // open loop at the integral's feedback
};

ClosedForms closed_forms(const PlantParams& p, const Design& d) {
  const double jm = p.Jm_kgm2, jl = p.Jl_kgm2, ks = p.Ks_Nm_rad, rg = p.Rg, kt = p.Kt_Nm_A;
  const double n0 = ks * kt * d.gain("K_i1") / (jm * rg);                                  // (3.14)
  const double d2 = kt * d.gain("f_s") / (jm * rg);                                        // (3.15)
  const double d1 = ks * kt * d.gain("K_pt") / (jm * rg) + ks / jl + ks / (jm * rg * rg);  // (3.16)
  const double d0 = ks * kt * d.gain("K_i1") / (jm * rg);                                  // (3.17)
  const double g = d.gain("g_dl_rad_s");
  const double wa2 = ks / jl;
  const test::Poly den{d0, d1, d2, 1.0};
  const test::Poly cube = test::poly_from_poles({g, g, g});
  // s wa^2 [1 + d2 s (s + 3g)/(s + g)^3]: the VDO's error (A.4) fed back through f_s.
  test::Poly vdo_num = cube;
  const test::Poly extra = test::polymul({0.0, d2}, {3.0 * g, 1.0});
  for (std::size_t i = 0; i < extra.size(); ++i) vdo_num[i] += extra[i];
  return {{{n0}, den},
          {{0.0, wa2}, den},
          {test::polymul({0.0, wa2}, vdo_num), test::polymul(den, cube)},
          {{n0}, {0.0, d1, d2, 1.0}}};
}

Diagram loop(const Controller& c, const PlantParams& p) {
  return close_loop(c.diagram(), two_inertia_model(p, {}), {"plant.tau_s_Nm"});
}

// Frequency domain, friction-free joint (the MNC then has nothing to do): command response
// (3.12), external torque response (3.13) including the VDO's (A.4), and the open loop cut at
// "loop_feedback" is d_0 / (s^3 + d_2 s^2 + d_1 s), so that G_cl = G_op / (1 + G_op).
TEST(ControllerTtcMnc, LinearLoopIs312And313WithA4) {
  PlantParams p = nominal();
  p.Dm_Nms_rad = 0.0;
  const Controller c = make_controller({"ttc_mnc", {}, {}}, p, kTs);
  const ClosedForms cf = closed_forms(p, c.design());
  const Diagram cl = loop(c, p);
  const StateSpace m = cl.linear_model();
  const StateSpace open = test::cut_at(cl, "ctrl.loop_feedback").linear_model();
  const double floor = 1e-10 * std::abs(cf.g_d_vdo.at_omega(350.0));
  for (const double w : test::logspace(1.0, 1e4, 50)) {
    const auto h = m.frequency_response(w);
    EXPECT_LT(std::abs(h(0, 0) - cf.g_tau.at_omega(w)), 1e-9 * std::abs(cf.g_tau.at_omega(w))) << w;
    EXPECT_LT(std::abs(h(0, 1) - cf.g_d_vdo.at_omega(w)),
              1e-9 * std::abs(cf.g_d_vdo.at_omega(w)) + floor)
        << w;
    const auto o = open.frequency_response(w)(0, 0);
    EXPECT_LT(std::abs(o - cf.g_op.at_omega(w)), 1e-9 * std::abs(cf.g_op.at_omega(w))) << w;
    const auto g_op = cf.g_op.at_omega(w);
    EXPECT_LT(std::abs(g_op / (1.0 + g_op) - cf.g_tau.at_omega(w)),
              1e-12 * std::abs(cf.g_tau.at_omega(w)));
  }
}

// Time domain at Ts = 125 us: the real controller stepped against the ZOH linear plant, against
// the exact step responses of the closed forms.
TEST(ControllerTtcMnc, StepResponsesMatchClosedForms) {
  for (const bool friction : {false, true}) {
    PlantParams p = nominal();
    if (!friction) p.Dm_Nms_rad = 0.0;
    const PlantParams nominal_params = nominal();  // the controller is built on the profile
    Controller c = make_controller({"ttc_mnc", {}, {}}, nominal_params, kTs);
    const ClosedForms cf = closed_forms(nominal_params, c.design());
    const StateSpace plant = two_inertia_model(p, {});
    const int n = 480;                      // 60 ms
    auto ref = [](double) { return 4.0; };  // Section 3.3.1: +-4 N m commands
    auto none = [](double) { return 0.0; };
    c.reset();
    const auto cmd = test::simulate_loop(c, plant, ref, none, n).channel("tau_s_Nm");
    const double e_cmd = test::nrmse(cmd, test::step_response(cf.g_tau, kTs, n, 4.0));
    EXPECT_LT(e_cmd, 0.01) << "friction " << friction;
    c.reset();
    auto step = [](double) { return 1.0; };
    const auto ext = test::simulate_loop(c, plant, none, step, n).channel("tau_s_Nm");
    const double e_vdo = test::nrmse(ext, test::step_response(cf.g_d_vdo, kTs, n));
    const double e_ideal = test::nrmse(ext, test::step_response(cf.g_d, kTs, n));
    EXPECT_LT(e_vdo, 0.01) << "friction " << friction;
    const std::string tag = friction ? "_friction" : "";
    RecordProperty("nrmse_312" + tag, std::to_string(e_cmd));
    RecordProperty("nrmse_313_A4" + tag, std::to_string(e_vdo));
    RecordProperty("nrmse_313_ideal_vdo" + tag, std::to_string(e_ideal));
  }
}

// The controller's own diagram with the VDO block cut out (test::cut_at): its estimate
// "omega_s_hat_rad_s" becomes one more input, where a test feeds the true omega_s.
Diagram with_true_omega_s(const Controller& c) {
  return test::cut_at(c.diagram(), "omega_s_hat_rad_s");
}

// tau_s after a unit step of the external torque, stepped at ts against the ZOH linear plant as in
// simulate_loop, with the plant's true omega_s = omega_m / R_g - omega_l where the VDO's estimate
// goes; every other block (I-P TTC, MNC) is the real one.
std::vector<double> true_omega_s_step(const PlantParams& plant, double ts, int n) {
  const Controller c = make_controller({"ttc_mnc", {}, {}}, nominal(), ts);
  DiagramRuntime rt(with_true_omega_s(c), ts);
  const StateSpace p = discretize_zoh(two_inertia_model(plant, {}), ts);
  Eigen::VectorXd x = Eigen::VectorXd::Zero(p.states());
  std::vector<double> tau_s;
  for (int k = 0; k < n; ++k) {
    const Eigen::VectorXd y = p.C * x + p.D.col(1) * 1.0;
    const double omega_s = y(1) / plant.Rg - y(6);  // omega_m_rad_s, omega_l_rad_s
    const std::array<double, kControllerInputs.size() + 1> in = {y(0), y(1), y(2), y(3),
                                                                 y(4), y(5), 0.0,  omega_s};
    double iq_ref = 0.0;
    rt.step(in, {&iq_ref, 1});
    x = p.A * x + p.B * Eigen::Vector2d(iq_ref, 1.0);
    tau_s.push_back(y(3));
  }
  return tau_s;
}

// (3.13) as printed assumes the VDO's estimate equal to the actual omega_s (Appendix A.2). With
// the true omega_s in its place the continuous loop is exactly (3.13) (frequency domain, 1e-9),
// and the stepped loop approaches it at first order in Ts: the remaining error is the ZOH's
// half-sample delay, not the model. Measured NRMSE over 60 ms, friction-free joint: 1.37 % at
// Ts = 125 us, 0.68 % at 62.5 us, 0.34 % at 31.25 us (the sim rig's substep); with the profile's
// D_m left to the MNC (bandwidth g_dm = 628 rad/s, which (3.13) takes as ideal): 1.71 %, 1.02 %,
// 0.68 %.
TEST(ControllerTtcMnc, TrueOmegaSInPlaceOfTheVdoIs313AsPrinted) {
  PlantParams free = nominal();
  free.Dm_Nms_rad = 0.0;
  const Controller c = make_controller({"ttc_mnc", {}, {}}, free, kTs);
  const ClosedForms cf = closed_forms(free, c.design());
  // Continuous: plant outputs into the controller inputs, the true omega_s into the cut input.
  Diagram cl;
  cl.input("ref").input("tau_ext_in_Nm");
  cl.block("plant", two_inertia_model(free, {}), {"ctrl.iq_ref_A", "tau_ext_in_Nm"},
           std::vector<std::string>(kPlantOutputs.begin(), kPlantOutputs.end()));
  cl.sum("omega_s_true_rad_s", {{1.0 / free.Rg, "omega_m_rad_s"}, {-1.0, "omega_l_rad_s"}});
  std::map<std::string, std::string> bind;
  for (const auto name : kControllerInputs) bind[std::string(name)] = std::string(name);
  bind["omega_s_hat_rad_s"] = "omega_s_true_rad_s";
  cl.include(with_true_omega_s(c), "ctrl.", bind);
  cl.output("tau_s_Nm");
  const StateSpace m = cl.linear_model();
  const double floor = 1e-10 * std::abs(cf.g_d.at_omega(350.0));  // G_D -> 0 as s -> 0
  for (const double w : test::logspace(1.0, 1e4, 50)) {
    const auto h = m.frequency_response(w);
    const auto g_tau = cf.g_tau.at_omega(w);  // (3.12): the command path holds too
    const auto g_d = cf.g_d.at_omega(w);      // (3.13) as printed
    EXPECT_LT(std::abs(h(0, 0) - g_tau), 1e-9 * std::abs(g_tau)) << w;
    EXPECT_LT(std::abs(h(0, 1) - g_d), 1e-9 * std::abs(g_d) + floor) << w;
  }

  // Stepped: below 1 % at Ts / 4; at Ts below 2 %, halving with Ts (friction-free).
  const double t_end = 0.06;
  double previous = 0.0;
  for (const double ts : {kTs, kTs / 2.0, kTs / 4.0}) {
    const int n = static_cast<int>(std::lround(t_end / ts));
    const auto closed = test::step_response(cf.g_d, ts, n);
    const auto tau_s = true_omega_s_step(free, ts, n);
    const double e = test::nrmse(tau_s, closed);
    const double e_friction = test::nrmse(true_omega_s_step(nominal(), ts, n), closed);
    EXPECT_LT(e, ts == kTs ? 0.02 : 0.01) << ts;
    EXPECT_LT(e_friction, ts == kTs / 4.0 ? 0.01 : 0.02) << ts;
    if (previous > 0.0) {
      EXPECT_NEAR(e / previous, 0.5, 0.05) << ts;
    }
    previous = e;
    // Not a vanishing response: (3.13)'s peak is a sizeable part of the external torque.
    EXPECT_GT(*std::max_element(closed.begin(), closed.end()), 0.05);
    const std::string us = std::to_string(static_cast<int>(std::lround(ts * 1e6)));
    RecordProperty("nrmse_313_true_omega_s_Ts_" + us + "us", std::to_string(e));
    RecordProperty("nrmse_313_true_omega_s_friction_Ts_" + us + "us", std::to_string(e_friction));
  }
}

// (3.13) alone assumes an ideal VDO; with g_dl = 350 rad/s the VDO's error (A.4) dominates the
// external-torque response, and a faster VDO only slowly approaches (3.13) (the error term is
// about 3 d_2 s / g_dl). Measured here, and recorded.
TEST(ControllerTtcMnc, IdealVdoClosedFormNeedsVeryFastVdo) {
  PlantParams p = nominal();
  p.Dm_Nms_rad = 0.0;
  double previous = 1e300;
  for (const double g_dl : {350.0, 1000.0, 3000.0}) {
    Controller c = make_controller({"ttc_mnc", {{"g_dl_rad_s", g_dl}}, {}}, p, kTs);
    const ClosedForms cf = closed_forms(p, c.design());
    const int n = 480;
    const auto ext =
        test::simulate_loop(
            c, two_inertia_model(p, {}), [](double) { return 0.0; }, [](double) { return 1.0; }, n)
            .channel("tau_s_Nm");
    const double e = test::nrmse(ext, test::step_response(cf.g_d, kTs, n));
    RecordProperty("nrmse_313_ideal_vdo_g_dl_" + std::to_string(static_cast<int>(g_dl)),
                   std::to_string(e));
    EXPECT_LT(e, previous) << g_dl;
    previous = e;
  }
  EXPECT_GT(previous, 0.01);  // even at 3000 rad/s (3.13) is not reached
}

TEST(ControllerTtcMnc, NamedSignalsAndAllocationFreeStep) {
  Controller c = make_controller({"ttc_mnc", {}, {}}, nominal(), kTs);
  for (const char* name : {"omega_s_hat_rad_s", "loop_feedback", "tau_dm_hat_Nm", "iq_ttc_A"}) {
    EXPECT_GE(c.signal_index(name), 0) << name;
  }
  const test::StepProbe probe = test::probe_steps(c);
  EXPECT_EQ(probe.allocations, 0u);
  EXPECT_TRUE(std::isfinite(probe.sum));
}

}  // namespace
}  // namespace jointrig
