// The simulated rig's command delay ([rig] delay_periods): a fixed FIFO of whole periods, and the
// same loop as the discrete analysis with z^-N on the command path, so that the simulated rig and
// the analysis (and an emulated CAN rig whose drives apply their target at the next SYNC) agree
// on which loops are stable.

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>

#include "rigs/profile/profile.hpp"
#include "rigs/sim/sim_rig.hpp"
#include "rt_core/analysis/joint_loop.hpp"
#include "rt_core/analysis/stability.hpp"
#include "rt_core/controllers/controller.hpp"
#include "tests/support/alloc_counter.hpp"

namespace jointrig {
namespace {

TEST(SimDelay, CommandIsAppliedWholePeriodsLater) {
  const RigProfile p = load_profile("default");
  for (const int n : {0, 1, 3}) {
    SimConfig c = SimConfig::nominal(p.plant);
    c.command_delay_periods = n;
    SimRig rig(c, 1e-3);
    rig.activate();
    Sensors s;
    for (int k = 0; k < 6; ++k) {
      ASSERT_EQ(rig.write({static_cast<double>(k + 1), 0.0}), RigStatus::ok);
      ASSERT_EQ(rig.read(s), RigStatus::ok);
      // The ideal rig's current is the applied reference: write k applies write k - n's.
      EXPECT_EQ(s.iq_A, k >= n ? static_cast<double>(k + 1 - n) : 0.0)
          << "N = " << n << ", k = " << k;
    }
    // activate() empties the FIFO.
    rig.activate();
    ASSERT_EQ(rig.write({7.0, 0.0}), RigStatus::ok);
    ASSERT_EQ(rig.read(s), RigStatus::ok);
    EXPECT_EQ(s.iq_A, n == 0 ? 7.0 : 0.0) << "N = " << n;
  }
}

TEST(SimDelay, DelayIsCheckedAndTheProfileSetsIt) {
  SimConfig c = SimConfig::nominal(load_profile("default").plant);
  c.command_delay_periods = kMaxSimDelayPeriods + 1;
  EXPECT_THROW(SimRig(c, 1e-3), std::invalid_argument);
  c.command_delay_periods = -1;
  EXPECT_THROW(SimRig(c, 1e-3), std::invalid_argument);
  EXPECT_EQ(load_profile("default").sim.command_delay_periods, 0);
  const RigProfile k = load_profile("sim_1khz");
  EXPECT_EQ(k.delay_periods, 1);
  EXPECT_EQ(k.sim.command_delay_periods, 1);
}

TEST(SimDelay, WriteWithDelayDoesNotAllocate) {
  SimConfig c = SimConfig::nominal(load_profile("default").plant);
  c.command_delay_periods = 4;
  SimRig rig(c, 1e-3);
  rig.activate();
  Sensors s;
  const test::AllocationGuard guard;
  for (int k = 0; k < 100; ++k) {
    (void)rig.write({0.01 * k, 0.0});
    (void)rig.read(s);
  }
  EXPECT_EQ(guard.allocations(), 0U);
}

// Growth rate per tick of |tau_s| after a one-tick load disturbance, closed loop on the ideal
// simulated rig of the nominal plant (bilateral K_e = K_en) with the profile's delay: the slope of
// log max |tau_s| over two windows. `expected` (the analysis' log max |z|) only places the
// windows, early enough for a fast-growing loop to stay finite and late enough for the slowest
// to have risen out of its transient.
double simulated_growth_per_tick(const ControllerSpec& spec, const RigProfile& p, double expected) {
  SimConfig c = SimConfig::nominal(p.plant);
  c.command_delay_periods = p.delay_periods;
  SimRig rig(c, p.period_s);
  rig.activate();
  Controller ctrl = make_controller(spec, p.plant, p.period_s);
  Sensors s;
  constexpr int kTicks = 3000;
  constexpr int kWindow = 200;
  // Past the transient, and before a fast-growing loop overflows or a decaying one reaches
  // rounding noise.
  const bool fast = expected > 0.05;
  const int k1 = 100;
  const int k2 = fast ? 200 : 400;
  std::vector<double> tau(kTicks);
  for (int k = 0; k < k2 + kWindow; ++k) {
    (void)rig.read(s);
    tau[static_cast<std::size_t>(k)] = std::abs(s.tau_s_Nm);
    const double iq = ctrl.step(s, 0.0);
    if (!std::isfinite(iq)) break;
    (void)rig.write({iq, k == 0 ? 1e-3 : 0.0});
  }
  const auto peak = [&](int from) {
    return *std::max_element(tau.begin() + from, tau.begin() + from + kWindow);
  };
  return (std::log(peak(k2)) - std::log(peak(k1))) / (k2 - k1);
}

TEST(SimDelay, SimulatedRigAgreesWithTheDiscreteAnalysisWithDelay) {
  const RigProfile p = load_profile("sim_1khz");
  ASSERT_EQ(p.delay_periods, 1);
  for (const char* type : {"ttc_mnc", "rrc_ltc", "errc_ltc"}) {
    for (const bool profile_options : {false, true}) {
      ControllerSpec spec{type, {}, {}};
      if (profile_options) spec = profile_design(p, spec);
      analysis::JointLoopOptions o;
      o.delay_periods = p.delay_periods;
      const auto poles = analysis::pole_report(
          analysis::joint_loop(spec, p.plant, p.period_s, o).linear_model(p.period_s));
      const double predicted = std::log(poles.worst);  // per tick
      const double measured = simulated_growth_per_tick(spec, p, predicted);
      const std::string what =
          std::string(type) + (profile_options ? " with the profile's options" : " (seed)");
      // The seed's loops are unstable with the delay (issue 13); errc_ltc with the profile's
      // options is not (the profile allows neither ttc_mnc nor rrc_ltc: no options of its).
      if (!profile_options) {
        EXPECT_FALSE(poles.stable) << what;
      } else if (std::string(type) == "errc_ltc") {
        EXPECT_TRUE(poles.stable) << what;
      }
      // The simulated rig grows or decays as the analysis' slowest pole says.
      EXPECT_EQ(measured > 0.0, !poles.stable) << what << ": " << measured << " per tick";
      // Growing, the slowest pole dominates within a few ticks: its rate, to 10 %. (Decaying, the
      // faster poles still count in the first hundreds of ticks.)
      if (!poles.stable) {
        EXPECT_NEAR(measured, predicted, 0.1 * predicted) << what;
      }
    }
  }
}

}  // namespace
}  // namespace jointrig
