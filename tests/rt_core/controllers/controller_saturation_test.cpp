// Saturation feedback (rt_core/controllers/controller.hpp): Controller::step(s, ref, CommandLimit)
// against the old way, the unlimited step(s, ref) clamped outside the controller. A step into the
// current limit, closed against the ZOH linear plant (as tests/support/closed_loop_sim.cpp does):
// the old way winds up (the integrators, and the observers that think the unlimited command was
// applied), the new one recovers without the windup overshoot and keeps the observers' estimates
// right.

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <functional>
#include <limits>
#include <string>
#include <vector>

#include "rigs/profile/profile.hpp"
#include "rigs/sim/sim_rig.hpp"
#include "rt_core/controllers/controller.hpp"
#include "rt_core/linear/plant_model.hpp"
#include "tests/support/alloc_counter.hpp"

namespace jointrig {
namespace {

enum class Limiting {
  clamped_outside,  // step(s, ref), then clamp: what the supervisor did to the old controller
  fed_back,         // step(s, ref, limit)
};

struct LimitedRun {
  std::vector<double> omega_m_rad_s;
  std::vector<double> tau_s_Nm;
  std::vector<double> applied_A;  // the current reference the plant received
  std::vector<double> estimate;   // the controller signal `estimate` (e.g. an observer's output)
  std::vector<double> disturbance_Nm;  // the true tau_m^dis = D_m omega_m + tau_s / R_g
};

// `samples` ticks of `c` against the linear plant (free load), the reference ref(t) and the
// command limited to +-limit_A. The sensors are read before the tick's write (closed_loop_sim).
LimitedRun run(Controller& c, const PlantParams& plant, const std::function<double(double)>& ref,
               double limit_A, Limiting limiting, int samples, const std::string& estimate = "") {
  const StateSpace p = discretize_zoh(two_inertia_model(plant, {}), c.period_s());
  const int estimate_index = estimate.empty() ? -1 : c.signal_index(estimate);
  if (!estimate.empty()) {
    EXPECT_GE(estimate_index, 0) << estimate;
  }
  Eigen::VectorXd x = Eigen::VectorXd::Zero(p.states());
  LimitedRun r;
  for (int k = 0; k < samples; ++k) {
    const Eigen::VectorXd y = p.C * x;
    Sensors s;
    s.theta_m_rad = y(0);
    s.omega_m_rad_s = y(1);
    s.iq_A = y(2);
    s.tau_s_Nm = y(3);
    s.a_l_rad_s2 = y(4);
    s.theta_l_rad = y(5);
    s.omega_l_rad_s = y(6);
    const double r_k = ref(k * c.period_s());
    double applied = 0.0;
    if (limiting == Limiting::fed_back) {
      applied = c.step(s, r_k, {0.0, limit_A});
    } else {
      applied = std::clamp(c.step(s, r_k), -limit_A, limit_A);
    }
    x = p.A * x + p.B * Eigen::Vector2d(applied, 0.0);
    r.omega_m_rad_s.push_back(y(1));
    r.tau_s_Nm.push_back(y(3));
    r.applied_A.push_back(applied);
    r.estimate.push_back(estimate_index >= 0 ? c.signal(estimate_index) : 0.0);
    r.disturbance_Nm.push_back(plant.Dm_Nms_rad * y(1) + y(9) / plant.Rg);  // tau_s_true_Nm
  }
  return r;
}

double overshoot(const std::vector<double>& y, double ref) {
  return *std::max_element(y.begin(), y.end()) - ref;
}

// Samples at which the applied command sat at the limit.
std::vector<std::size_t> saturated(const LimitedRun& r, double limit_A) {
  std::vector<std::size_t> at;
  for (std::size_t k = 0; k < r.applied_A.size(); ++k) {
    if (std::abs(r.applied_A[k]) == limit_A) at.push_back(k);
  }
  return at;
}

// tau_s after a torque pulse (tau^ref = height until end_s, then 0) into a current limit: the
// rise the wrong way after the drop (above tau_s at the drop), the swing below zero, the value at
// the end; for the unlimited loop, the old way (clamped outside) and the new (fed back).
struct PulseEnd {
  double rise_Nm = 0.0;
  double swing_Nm = 0.0;
  double final_Nm = 0.0;
};
struct PulseOutcome {
  PulseEnd linear, clamped_outside, fed_back;
  double linear_peak_A = 0.0;
  std::size_t saturated_samples = 0;  // fed back
};

PulseOutcome torque_pulse(const std::string& type, const PlantParams& plant, double period_s,
                          double height, double end_s, double total_s, double limit_A) {
  const int n = static_cast<int>(total_s / period_s);
  const auto drop = static_cast<std::size_t>(end_s / period_s);
  auto pulse = [&](double t) { return t < end_s ? height : 0.0; };
  auto after_drop = [&](const LimitedRun& r) {
    const auto begin = r.tau_s_Nm.begin() + static_cast<std::ptrdiff_t>(drop);
    const auto [lo, hi] = std::minmax_element(begin, r.tau_s_Nm.end());
    return PulseEnd{*hi - r.tau_s_Nm[drop], -*lo, r.tau_s_Nm.back()};
  };
  auto make = [&] { return make_controller({type, {}, {}}, plant, period_s); };
  Controller c_lin = make();
  Controller c_old = make();
  Controller c_new = make();
  const double inf = std::numeric_limits<double>::infinity();
  const LimitedRun lin = run(c_lin, plant, pulse, inf, Limiting::fed_back, n);
  const LimitedRun old = run(c_old, plant, pulse, limit_A, Limiting::clamped_outside, n);
  const LimitedRun now = run(c_new, plant, pulse, limit_A, Limiting::fed_back, n);
  PulseOutcome out{after_drop(lin), after_drop(old), after_drop(now), 0.0,
                   saturated(now, limit_A).size()};
  for (const double i : lin.applied_A) out.linear_peak_A = std::max(out.linear_peak_A, std::abs(i));
  return out;
}

RigProfile profile() {
  return load_profile("default");
}

// Unlimited, the three-argument step is the two-argument one plus the offset, bit for bit, every
// tick of a run (the states stay the same), for every controller; with an offset that varies and
// a limit that is never reached.
TEST(ControllerSaturation, UnlimitedStepIsTheLinearStepPlusOffsetBitForBit) {
  const RigProfile prof = profile();
  for (const auto& type : controller_types()) {
    Controller linear = make_controller({type, {}, {}}, prof.plant, prof.period_s);
    Controller limited = make_controller({type, {}, {}}, prof.plant, prof.period_s);
    const int iq = linear.signal_index("iq_ref_A");
    Sensors s;
    int differing = 0;
    for (int k = 0; k < 2000; ++k) {
      s.omega_m_rad_s = 0.5 * std::sin(0.01 * k);
      s.tau_s_Nm = 2.0 * std::cos(0.013 * k);
      s.a_l_rad_s2 = 0.001 * k;
      s.theta_l_rad = 1e-4 * k;
      const double offset = 0.3 * std::sin(0.07 * k);
      const CommandLimit limit{offset, k % 2 == 0 ? std::numeric_limits<double>::infinity() : 1e9};
      const double expected = linear.step(s, 1.0) + offset;
      const double got = limited.step(s, 1.0, limit);
      if (got != expected || limited.signal(iq) != linear.signal(iq)) ++differing;
    }
    EXPECT_EQ(differing, 0) << type;
  }
}

// The limited step allocates nothing, saturated or not, for every controller.
TEST(ControllerSaturation, LimitedStepNeverAllocates) {
  const RigProfile prof = profile();
  for (const auto& type : controller_types()) {
    Controller c = make_controller({type, {}, {}}, prof.plant, prof.period_s);
    Sensors s;
    double sum = 0.0;
    const test::AllocationGuard guard;
    for (int k = 0; k < 400; ++k) {
      s.omega_m_rad_s = 0.01 * std::sin(0.01 * k);
      s.tau_s_Nm = 0.1 * std::cos(0.01 * k);
      sum += c.step(s, k < 200 ? 1.0 : 1e4, {0.1, 0.5});  // the large reference saturates
    }
    EXPECT_EQ(guard.allocations(), 0u) << type;
    EXPECT_TRUE(std::isfinite(sum)) << type;
  }
}

// A non-finite command is passed on unchanged, for the supervisor to trip on.
TEST(ControllerSaturation, NonFiniteCommandPassesTheLimitUnchanged) {
  const RigProfile prof = profile();
  Controller c = make_controller({"none", {}, {}}, prof.plant, prof.period_s);
  EXPECT_TRUE(std::isnan(c.step({}, std::nan(""), {0.0, 1.0})));
  EXPECT_EQ(c.step({}, std::numeric_limits<double>::infinity(), {0.0, 1.0}),
            std::numeric_limits<double>::infinity());
  EXPECT_EQ(c.step({}, 5.0, {0.0, 1.0}), 1.0);
  EXPECT_EQ(c.step({}, -5.0, {0.5, 1.0}), -1.0);
}

// Motor-side PI velocity control (Fig. 4.8) on the free joint, a velocity step that asks for
// about ten times the current limit. Clamped outside, the PI integral and the FPIDO (which takes
// the missing current for a disturbance and adds it to the command, unbounded while saturated)
// wind up: omega_m overshoots by far more than the unlimited linear loop does. Fed back, it
// overshoots no more than the linear loop plus 1 % of the step, and settles.
TEST(ControllerSaturation, VelocityPiRecoversFromTheCurrentLimitWithoutWindup) {
  const RigProfile prof = profile();
  const double limit = prof.limits.current_A;
  const double ref = 200.0;  // omega_m^ref [rad/s]; K_ps * ref is about 10 times the limit
  const int n = static_cast<int>(0.2 / prof.period_s);
  const double inf = std::numeric_limits<double>::infinity();
  auto make = [&] { return make_controller({"velocity_pi", {}, {}}, prof.plant, prof.period_s); };
  Controller c_lin = make();
  Controller c_old = make();
  Controller c_new = make();
  auto step = [&](double) { return ref; };
  const LimitedRun lin = run(c_lin, prof.plant, step, inf, Limiting::fed_back, n);
  const LimitedRun old = run(c_old, prof.plant, step, limit, Limiting::clamped_outside, n);
  const LimitedRun now = run(c_new, prof.plant, step, limit, Limiting::fed_back, n);
  ASSERT_GT(saturated(now, limit).size(), 10u) << "the step must drive into the limit";
  const double os_lin = overshoot(lin.omega_m_rad_s, ref);
  const double os_old = overshoot(old.omega_m_rad_s, ref);
  const double os_new = overshoot(now.omega_m_rad_s, ref);
  RecordProperty("overshoot_linear_rad_s", std::to_string(os_lin));
  RecordProperty("overshoot_clamped_outside_rad_s", std::to_string(os_old));
  RecordProperty("overshoot_fed_back_rad_s", std::to_string(os_new));
  EXPECT_GT(os_old, os_lin + 0.1 * ref) << "the old way must show the windup";
  EXPECT_LT(os_new, std::max(os_lin, 0.0) + 0.01 * ref);
  EXPECT_LT(std::abs(now.omega_m_rad_s.back() - ref), 1e-3 * ref);
}

// The velocity step of VelocityPiRecoversFromTheCurrentLimitWithoutWindup on the simulated rig as
// the profile describes it (Coulomb friction, 2 kHz current loop, the drive's own 15 A limit,
// sensor noise and quantisation), with the free load: the profile's 12 A limit clamped outside
// winds up (omega_m overshoots by more than half the step), fed back it does not (below 10 %, and
// omega_m ends within 1 % of the step).
TEST(ControllerSaturation, VelocityPiOnTheSimulatedRigRecoversWithoutWindup) {
  const RigProfile prof = profile();
  SimConfig sim = prof.sim;
  sim.environment.mode = EnvironmentMode::none;
  const double limit = prof.limits.current_A;
  const double ref = 200.0;  // omega_m^ref [rad/s]
  const int n = static_cast<int>(0.2 / prof.period_s);
  auto omega_m = [&](Limiting limiting) {
    SimRig rig(sim, prof.period_s);
    rig.activate();
    Controller c = make_controller({"velocity_pi", {}, {}}, prof.plant, prof.period_s);
    std::vector<double> out;
    Sensors s;
    for (int k = 0; k < n; ++k) {
      EXPECT_EQ(rig.read(s), RigStatus::ok);
      const double iq = limiting == Limiting::fed_back ? c.step(s, ref, {0.0, limit})
                                                       : std::clamp(c.step(s, ref), -limit, limit);
      EXPECT_EQ(rig.write({iq, 0.0}), RigStatus::ok);
      out.push_back(s.omega_m_rad_s);
    }
    rig.deactivate();
    return out;
  };
  const std::vector<double> old = omega_m(Limiting::clamped_outside);
  const std::vector<double> now = omega_m(Limiting::fed_back);
  RecordProperty("sim_overshoot_clamped_outside_rad_s", std::to_string(overshoot(old, ref)));
  RecordProperty("sim_overshoot_fed_back_rad_s", std::to_string(overshoot(now, ref)));
  EXPECT_GT(overshoot(old, ref), 0.5 * ref) << "the old way must show the windup";
  EXPECT_LT(overshoot(now, ref), 0.1 * ref);
  EXPECT_LT(std::abs(now.back() - ref), 0.01 * ref);
}

// I-P TTC with VDO and MNC (Fig. 3.4) on the free, friction-free joint: a torsion torque pulse
// (10 N m for 0.1 s, then 0) under a current limit (1 A) below what holding 10 N m against the
// accelerating load takes, so that the loop sits at the limit until the pulse ends. Clamped
// outside, the I-P integral (and the MNC) wound up meanwhile: after the pulse tau_s rises the
// wrong way, then swings far below zero, and has not settled 0.2 s later. Fed back, tau_s
// returns to zero with no swing below it and settles; the unlimited linear loop does not swing.
TEST(ControllerSaturation, TtcMncRecoversFromTheCurrentLimitWithoutWindup) {
  RigProfile prof = profile();
  prof.plant.Dm_Nms_rad = 0.0;
  const double height = 10.0;  // tau_s^ref [N m]
  const double limit = 1.0;    // [A]
  const PulseOutcome r =
      torque_pulse("ttc_mnc", prof.plant, prof.period_s, height, 0.1, 0.3, limit);
  ASSERT_GT(r.linear_peak_A, limit);
  ASSERT_GT(r.saturated_samples, 100u) << "the pulse must drive into the limit";
  RecordProperty("swing_below_zero_linear_Nm", std::to_string(r.linear.swing_Nm));
  RecordProperty("swing_below_zero_clamped_outside_Nm", std::to_string(r.clamped_outside.swing_Nm));
  RecordProperty("swing_below_zero_fed_back_Nm", std::to_string(r.fed_back.swing_Nm));
  RecordProperty("wrong_way_rise_clamped_outside_Nm", std::to_string(r.clamped_outside.rise_Nm));
  RecordProperty("wrong_way_rise_fed_back_Nm", std::to_string(r.fed_back.rise_Nm));
  EXPECT_LT(r.linear.swing_Nm, 0.01 * height);
  EXPECT_LT(r.linear.rise_Nm, 0.01 * height);
  EXPECT_GT(r.clamped_outside.swing_Nm, 0.5 * height) << "the old way must show the windup";
  EXPECT_GT(std::abs(r.clamped_outside.final_Nm), 0.1 * height) << "and must not have settled";
  EXPECT_LT(r.fed_back.swing_Nm, 0.01 * height);
  EXPECT_LT(r.fed_back.rise_Nm, 0.1 * height);
  EXPECT_LT(std::abs(r.fed_back.final_Nm), 1e-3 * height);
}

// Load-side torque control on the ERRC (Fig. 4.12) on the free joint, a 30 N m pulse for 0.15 s
// into a 1 A limit: only its inner PI velocity loop is tracked (and the FPIDO fed back), not the
// ERRC's torque integral (controller.hpp). Clamped outside, tau_s swings far below zero after the
// pulse and has not settled 0.25 s later; fed back, it does neither.
TEST(ControllerSaturation, ErrcLtcRecoversFromTheCurrentLimitWithoutWindup) {
  const RigProfile prof = profile();
  const double height = 30.0;  // tau_l^cmd [N m]
  const double limit = 1.0;    // [A]
  const PulseOutcome r =
      torque_pulse("errc_ltc", prof.plant, prof.period_s, height, 0.15, 0.4, limit);
  ASSERT_GT(r.linear_peak_A, limit);
  ASSERT_GT(r.saturated_samples, 100u) << "the pulse must drive into the limit";
  RecordProperty("errc_swing_below_zero_linear_Nm", std::to_string(r.linear.swing_Nm));
  RecordProperty("errc_swing_below_zero_clamped_outside_Nm",
                 std::to_string(r.clamped_outside.swing_Nm));
  RecordProperty("errc_swing_below_zero_fed_back_Nm", std::to_string(r.fed_back.swing_Nm));
  EXPECT_LT(r.linear.swing_Nm, 0.01 * height);
  EXPECT_GT(r.clamped_outside.swing_Nm, 0.5 * height) << "the old way must show the windup";
  EXPECT_GT(std::abs(r.clamped_outside.final_Nm), 0.05 * height) << "and must not have settled";
  EXPECT_LT(r.fed_back.swing_Nm, 0.01 * height);
  EXPECT_LT(std::abs(r.fed_back.final_Nm), 1e-3 * height);
}

// The MNC of ttc_mnc on a friction-free, free joint, where the disturbance it estimates (tau_dm of
// (2.9): friction, model mismatch) is zero: while the command sits at the limit its estimate
// stays near zero when fed the applied current (within 5 % of the torque at the limit: what is
// left is the sampling of the plant's motion at the switches into and out of the limit), and is
// far off (the missing current, taken for a disturbance) when fed the unlimited one.
TEST(ControllerSaturation, MncEstimateStaysRightWhileSaturated) {
  RigProfile prof = profile();
  prof.plant.Dm_Nms_rad = 0.0;
  const double limit = 1.0;  // [A], below what holding 10 N m on the free load takes
  const int n = static_cast<int>(0.05 / prof.period_s);
  auto make = [&] { return make_controller({"ttc_mnc", {}, {}}, prof.plant, prof.period_s); };
  Controller c_old = make();
  Controller c_new = make();
  const std::string est = "tau_dm_hat_Nm";
  auto step = [](double) { return 10.0; };  // tau_s^ref [N m]
  const LimitedRun old = run(c_old, prof.plant, step, limit, Limiting::clamped_outside, n, est);
  const LimitedRun now = run(c_new, prof.plant, step, limit, Limiting::fed_back, n, est);
  const std::vector<std::size_t> sat_old = saturated(old, limit);
  const std::vector<std::size_t> sat_new = saturated(now, limit);
  ASSERT_GT(sat_new.size(), 100u);
  ASSERT_GT(sat_old.size(), 100u);
  const double scale = prof.plant.Kt_Nm_A * limit;  // the torque at the limit [N m]
  double worst_new = 0.0;
  double worst_old = 0.0;
  for (const std::size_t k : sat_new) worst_new = std::max(worst_new, std::abs(now.estimate[k]));
  for (const std::size_t k : sat_old) worst_old = std::max(worst_old, std::abs(old.estimate[k]));
  RecordProperty("mnc_worst_fed_back_Nm", std::to_string(worst_new));
  RecordProperty("mnc_worst_clamped_outside_Nm", std::to_string(worst_old));
  EXPECT_LT(worst_new, 0.05 * scale);
  EXPECT_GT(worst_old, scale);
}

// The DOB of the acceleration control (Fig. 2.6) on the free joint, an acceleration reference
// that needs three times the limit, so that the command sits at the limit throughout. Fed back,
// its estimate is the true tau_m^dis = D_m omega_m + tau_s / R_g through its own low pass
// g_dm / (s + g_dm) of (2.4) (here applied to the sampled truth, ZOH at Ts), within 5 % of the
// torque at the limit; clamped outside, it is off by more than that torque (the missing current).
TEST(ControllerSaturation, DobEstimateStaysRightWhileSaturated) {
  const RigProfile prof = profile();
  const double ts = prof.period_s;
  const double limit = prof.limits.current_A;
  const double a_ref = 3.0 * limit * prof.plant.Kt_Nm_A / prof.plant.Jm_kgm2;  // [rad/s^2]
  const int n = static_cast<int>(0.02 / ts);
  auto make = [&] { return make_controller({"dob", {}, {}}, prof.plant, ts); };
  Controller c_old = make();
  Controller c_new = make();
  const double g_dm = c_new.design().gain("g_dm_rad_s");
  const std::string est = "tau_dis_hat_Nm";
  auto step = [&](double) { return a_ref; };
  const LimitedRun old = run(c_old, prof.plant, step, limit, Limiting::clamped_outside, n, est);
  const LimitedRun now = run(c_new, prof.plant, step, limit, Limiting::fed_back, n, est);
  ASSERT_EQ(saturated(now, limit).size(), static_cast<std::size_t>(n));
  ASSERT_EQ(saturated(old, limit).size(), static_cast<std::size_t>(n));
  const double scale = prof.plant.Kt_Nm_A * limit;
  const double pole = std::exp(-g_dm * ts);
  const auto settled = static_cast<std::size_t>(5.0 / g_dm / ts);  // five time constants
  double filtered =
      0.0;  // the truth through g_dm / (s + g_dm), as the estimate of sample k sees it
  double worst_new = 0.0;
  double worst_old = 0.0;
  for (std::size_t k = 0; k < now.estimate.size(); ++k) {
    if (k >= settled) {
      worst_new = std::max(worst_new, std::abs(now.estimate[k] - filtered));
      worst_old = std::max(worst_old, std::abs(old.estimate[k] - filtered));
    }
    filtered = pole * filtered + (1.0 - pole) * now.disturbance_Nm[k];
  }
  RecordProperty("dob_worst_error_fed_back_Nm", std::to_string(worst_new));
  RecordProperty("dob_worst_error_clamped_outside_Nm", std::to_string(worst_old));
  EXPECT_LT(worst_new, 0.05 * scale);
  EXPECT_GT(worst_old, scale);
}

// DiagramRuntime::feed_back on a diagram small enough to step by hand: an observer-like integrator
// reads the output y = r + x_bc, a second integrator x_bc (k = 2) feeds it and has the
// back-calculation column c = 5. Limited by e, the observer integrates y + e and x_bc gets c e,
// both held over the period (exact ZOH of an integrator: Ts times the rate).
TEST(ControllerSaturation, FeedBackCorrectsTheStatesByTheirSensitivityToTheCommand) {
  const double ts = 1e-3;
  Diagram d;
  d.input("r");
  d.block("bc",
          StateSpace({Eigen::MatrixXd::Zero(1, 1), Eigen::MatrixXd::Constant(1, 1, 2.0),
                      Eigen::MatrixXd::Ones(1, 1), Eigen::MatrixXd::Zero(1, 1)}),
          {"r"}, {"x_bc"});
  d.sum("y", {{1.0, "r"}, {1.0, "x_bc"}});
  d.block("obs",
          StateSpace({Eigen::MatrixXd::Zero(1, 1), Eigen::MatrixXd::Ones(1, 1),
                      Eigen::MatrixXd::Ones(1, 1), Eigen::MatrixXd::Zero(1, 1)}),
          {"y"}, {"x_obs"});
  d.output("y");
  d.applied_command("y");
  d.back_calculation("bc", Eigen::VectorXd::Constant(1, 5.0));
  DiagramRuntime rt(d, ts);
  const int obs = rt.signal_index("x_obs");
  const int bc = rt.signal_index("x_bc");
  double y = 0.0;
  const double r = 3.0;
  rt.step({&r, 1}, {&y, 1});  // x = 0: y = 3
  EXPECT_EQ(y, 3.0);
  const double e = -1.0;  // applied 2
  rt.feed_back(e);
  rt.step({&r, 1}, {&y, 1});  // now the states after the corrected first step
  EXPECT_NEAR(rt.signal(obs), ts * (3.0 + e), 1e-15);
  EXPECT_NEAR(rt.signal(bc), ts * (2.0 * r + 5.0 * e), 1e-15);
  // The analysis does not see any of it: the linear model is the unlimited loop.
  const StateSpace m = d.linear_model(ts);
  EXPECT_EQ(m.inputs(), 1);
  EXPECT_DOUBLE_EQ(m.B(0, 0), 2.0 * ts);
}

// The diagram checks what the saturation feedback relies on.
TEST(ControllerSaturation, DiagramRejectsAnAppliedCommandThatIsNotTheOutput) {
  Diagram d;
  d.input("r");
  d.gain("half", 0.5, "r");
  d.gain("y", 1.0, "r");
  d.output("y");
  d.applied_command("half");
  EXPECT_THROW(DiagramRuntime(d, 1e-3), std::invalid_argument);
  EXPECT_THROW(d.back_calculation("no such block", Eigen::VectorXd::Ones(1)),
               std::invalid_argument);
  EXPECT_THROW(d.back_calculation("sum:y", Eigen::VectorXd::Ones(1)), std::invalid_argument);
}

}  // namespace
}  // namespace jointrig
