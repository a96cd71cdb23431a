#include "rt_core/experiment.hpp"

#include <gtest/gtest.h>

#include "rigs/profile.hpp"
#include "rigs/sim_rig.hpp"
#include "tests/support/alloc_counter.hpp"

namespace jointrig {
namespace {

TEST(ExperimentTick, CommandsTheControllerOutputPlusExcitationAndRecordsEveryTick) {
  const RigProfile p = load_profile("default");
  SimRig rig(p.sim, p.period_s);
  rig.activate();
  Controller c = make_controller({"none", {}, {}}, p.plant, p.period_s);
  const ExperimentSignals signals{Signal::step(1.0, 0.01), Signal::pulse(2.0, 0.02, 0.005),
                                  Signal::constant(0.25)};
  ExperimentTick tick(c, signals);
  Recording rec(recording_channels(&rig), 400, p.period_s);
  EXPECT_TRUE(rec.has("sim.tau_e_Nm"));
  const LoopOutcome out = run_ticks(rig, tick, rec, 400, &rig, nullptr);
  EXPECT_EQ(out.end, LoopOutcome::End::completed);
  ASSERT_EQ(rec.rows(), 400u);
  const auto t = rec.channel("t_s");
  const auto iq = rec.channel("iq_ref_A");
  const auto td = rec.channel("tau_d_cmd_Nm");
  for (std::size_t k = 0; k < rec.rows(); ++k) {
    EXPECT_DOUBLE_EQ(t[k], static_cast<double>(k) * p.period_s);
    EXPECT_DOUBLE_EQ(iq[k], signals.reference(t[k]) + 0.25);
    EXPECT_DOUBLE_EQ(td[k], signals.disturbance_Nm(t[k]));
  }
  // Sensors are recorded as read at the start of the tick: the first row is the rest state.
  EXPECT_DOUBLE_EQ(rec.channel("theta_m_rad")[0], 0.0);
  EXPECT_GT(rec.channel("theta_m_rad")[399], 0.0);
}

TEST(ExperimentTick, OfflineLoopDoesNotAllocate) {
  const RigProfile p = load_profile("default");
  SimRig rig(p.sim, p.period_s);
  rig.activate();
  Controller c = make_controller({"dob", {}, {}}, p.plant, p.period_s);
  const ExperimentSignals signals{Signal::chirp(10.0, 1.0, 50.0, 0.0, 0.1, false),
                                  Signal::constant(0.0), Signal::constant(0.0)};
  ExperimentTick tick(c, signals);
  Recording rec(recording_channels(&rig), 800, p.period_s);
  SafetySignals safety;
  Supervisor supervisor(SupervisorParams::for_limits(p.limits, p.period_s), safety);
  test::AllocationGuard guard;
  (void)run_ticks(rig, tick, rec, 800, &rig, &supervisor);
  EXPECT_EQ(guard.allocations(), 0u);
  EXPECT_EQ(rec.rows(), 800u);
}

TEST(ExperimentTick, TheSupervisorStopsTheRunAtTheFirstSampleBeyondALimit) {
  RigProfile p = load_profile("default");
  SimRig rig(p.sim, p.period_s);
  rig.activate();
  Controller c = make_controller({"none", {}, {}}, p.plant, p.period_s);
  // 11 A into the wall: 270 N m static, the torsion torque passes its 30 N m limit.
  const ExperimentSignals signals{Signal::constant(11.0), Signal::constant(0.0),
                                  Signal::constant(0.0)};
  ExperimentTick tick(c, signals);
  Recording rec(recording_channels(&rig), 80000, p.period_s);
  SupervisorParams sp = SupervisorParams::for_limits(p.limits, p.period_s);
  sp.watchdog_timeout_s = 0.0;
  SafetySignals safety;
  Supervisor supervisor(sp, safety);
  const LoopOutcome out = run_ticks(rig, tick, rec, 80000, &rig, &supervisor);
  EXPECT_EQ(out.end, LoopOutcome::End::tripped);
  EXPECT_EQ(out.trip.reason, TripReason::torsion_torque_limit);
  EXPECT_LT(out.ticks, 80000u);
  EXPECT_EQ(out.trip.tick + 1, out.ticks);
  EXPECT_EQ(rec.rows(), out.ticks);
  const auto tau = rec.channel("tau_s_Nm");
  EXPECT_GT(std::abs(tau[rec.rows() - 1]), p.limits.torsion_torque_Nm);
  EXPECT_LE(std::abs(tau[rec.rows() - 2]), p.limits.torsion_torque_Nm);
  // limit() zeroed the trip tick's command.
  EXPECT_EQ(rec.channel("iq_ref_A")[rec.rows() - 1], 0.0);
}

TEST(Recording, DropsAndCountsRowsBeyondItsCapacity) {
  Recording rec({"a", "b"}, 2, 1e-3);
  const double row[] = {1.0, 2.0};
  EXPECT_TRUE(rec.push(row));
  EXPECT_TRUE(rec.push(row));
  EXPECT_FALSE(rec.push(row));
  EXPECT_EQ(rec.dropped(), 1u);
  EXPECT_EQ(rec.channel("b")[1], 2.0);
  EXPECT_THROW((void)rec.channel("c"), std::invalid_argument);
  EXPECT_THROW(Recording({"a", "a"}, 1, 1e-3), std::invalid_argument);
}

// Every row has every channel; only the kept ones are stored.
TEST(Recording, StoresOnlyTheKeptChannels) {
  Recording rec({"a", "b", "c"}, 3, 1e-3, {"c", "a"});
  for (int k = 0; k < 3; ++k) {
    const auto row = rec.next_row();
    ASSERT_EQ(row.size(), 3u);
    for (std::size_t i = 0; i < 3; ++i) row[i] = 10.0 * k + static_cast<double>(i);
    ASSERT_TRUE(rec.commit_row());
  }
  EXPECT_EQ(rec.channels(), 3u);
  EXPECT_TRUE(rec.has("b"));
  EXPECT_FALSE(rec.stores("b"));
  EXPECT_TRUE(rec.stores("c"));
  EXPECT_EQ(std::vector<double>(rec.channel("a").begin(), rec.channel("a").end()),
            (std::vector<double>{0.0, 10.0, 20.0}));
  EXPECT_EQ(std::vector<double>(rec.channel(2).begin(), rec.channel(2).end()),
            (std::vector<double>{2.0, 12.0, 22.0}));
  try {
    (void)rec.channel("b");
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("no samples of channel 'b'"), std::string::npos);
  }
  EXPECT_THROW(Recording({"a"}, 1, 1e-3, {"z"}), std::invalid_argument);
}

}  // namespace
}  // namespace jointrig
