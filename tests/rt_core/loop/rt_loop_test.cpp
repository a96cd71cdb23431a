#include "rt_core/loop/rt_loop.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "rigs/profile/profile.hpp"
#include "rigs/sim/sim_rig.hpp"
#include "tests/support/alloc_counter.hpp"

namespace jointrig {
namespace {

// A rig that counts what the loop does to it. Its sensors are a free, motionless joint with a
// fresh sequence number on every read.
class CountingRig final : public Rig {
 public:
  [[nodiscard]] std::string_view name() const override { return "counting"; }
  void configure() override {}
  void activate() override {
    ++activations;
    active = true;
  }
  void deactivate() noexcept override {
    ++deactivations;
    active = false;
  }
  RigStatus read(Sensors& out) noexcept override {
    ++reads;
    out = sensors;
    out.valid = kAllChannels;
    out.sequence = ++sequence;
    return active ? RigStatus::ok : RigStatus::not_active;
  }
  RigStatus write(const Actuation& command) noexcept override {
    ++writes;
    if (commands.size() < commands.capacity()) commands.push_back(command);
    return active ? RigStatus::ok : RigStatus::not_active;
  }
  [[nodiscard]] double period_s() const override { return 125e-6; }
  [[nodiscard]] bool can_run_fast() const override { return true; }

  static constexpr std::uint32_t kAllChannels = 0xff;
  Sensors sensors;
  std::uint64_t sequence = 0;
  int activations = 0;
  int deactivations = 0;
  int reads = 0;
  int writes = 0;
  bool active = true;
  std::vector<Actuation> commands = [] {
    std::vector<Actuation> v;
    v.reserve(4096);
    return v;
  }();
};

SupervisorParams params_for(const Limits& limits, double period_s) {
  SupervisorParams sp = SupervisorParams::for_limits(limits, period_s);
  sp.watchdog_timeout_s = 0.0;
  return sp;
}

Limits wide_limits() {
  Limits l;
  l.current_A = 10.0;
  l.torsion_torque_Nm = 100.0;
  l.load_velocity_rad_s = 100.0;
  l.load_angle_min_rad = -10.0;
  l.load_angle_max_rad = 10.0;
  l.disturbance_torque_Nm = 100.0;
  return l;
}

std::unique_ptr<PreparedRun> constant_run(const PlantParams& plant, double period_s, double iq_A,
                                          std::uint64_t ticks) {
  return std::make_unique<PreparedRun>(
      std::make_unique<Controller>(make_controller({"none", {}, {}}, plant, period_s)),
      ExperimentSignals{Signal::constant(iq_A), Signal::constant(0.5), Signal::constant(0.0)},
      ticks);
}

TEST(RtLoop, CommandsTheControllerOutputPlusExcitationAndRecordsEveryTick) {
  const RigProfile p = load_profile("default");
  SimRig rig(p.sim, p.period_s);
  rig.activate();
  SafetySignals safety;
  Limits wide = p.limits;  // the environment's wall: this test is about recording, not limits
  wide.torsion_torque_Nm = 1e6;
  Supervisor supervisor(params_for(wide, p.period_s), safety);
  RtLoop loop(rig, supervisor, nullptr, true);
  PreparedRun run(
      std::make_unique<Controller>(make_controller({"none", {}, {}}, p.plant, p.period_s)),
      {Signal::step(1.0, 0.01), Signal::pulse(2.0, 0.02, 0.005), Signal::constant(0.25)}, 400);
  Recording rec(recording_channels(rig.channels()), 400, p.period_s);
  run.recording = &rec;
  EXPECT_TRUE(rec.has("sim.tau_e_Nm"));
  const LoopOutcome out = run_offline(loop, run);
  EXPECT_EQ(out.end, LoopOutcome::End::completed) << to_string(out.trip.reason);
  EXPECT_EQ(out.ticks, 400u);
  ASSERT_EQ(rec.rows(), 400u);
  const auto t = rec.channel("t_s");
  const auto iq = rec.channel("iq_ref_A");
  const auto td = rec.channel("tau_d_cmd_Nm");
  for (std::size_t k = 0; k < rec.rows(); ++k) {
    EXPECT_DOUBLE_EQ(t[k], static_cast<double>(k) * p.period_s);
    EXPECT_DOUBLE_EQ(iq[k], run.signals.reference(t[k]) + 0.25);
    EXPECT_DOUBLE_EQ(td[k], run.signals.disturbance_Nm(t[k]));
  }
  // Sensors are recorded as read at the start of the tick: the first row is the rest state.
  EXPECT_DOUBLE_EQ(rec.channel("theta_m_rad")[0], 0.0);
  EXPECT_GT(rec.channel("theta_m_rad")[399], 0.0);
}

SimRig& activated(SimRig& rig) {
  rig.activate();
  return rig;
}

// The default profile's simulated rig, activated, under a supervisor with its limits.
struct SimLoop {
  RigProfile p = load_profile("default");
  SimRig rig{p.sim, p.period_s};
  SafetySignals safety;
  Supervisor supervisor{params_for(p.limits, p.period_s), safety};
  RtLoop loop{activated(rig), supervisor, nullptr, true};
};

TEST(RtLoop, TheTickAllocatesNothingRunningOrIdle) {
  SimLoop sim;
  const RigProfile& p = sim.p;
  SimRig& rig = sim.rig;
  SafetySignals& safety = sim.safety;
  RtLoop& loop = sim.loop;
  PreparedRun run(
      std::make_unique<Controller>(make_controller({"dob", {}, {}}, p.plant, p.period_s)),
      {Signal::chirp(10.0, 1.0, 50.0, 0.0, 0.1, false), Signal::constant(0.0),
       Signal::constant(0.0)},
      800);
  Recording rec(recording_channels(rig.channels()), 800, p.period_s);
  run.recording = &rec;
  test::AllocationGuard guard;
  (void)run_offline(loop, run);
  for (int k = 0; k < 100; ++k) (void)loop.tick(0);  // idle
  safety.estop.store(true);
  for (int k = 0; k < 10; ++k) (void)loop.tick(0);  // the trip, its ramp, deactivate()
  EXPECT_EQ(guard.allocations(), 0u);
  EXPECT_EQ(rec.rows(), 800u);
  EXPECT_EQ(loop.state(), RtLoop::State::tripped);
}

TEST(RtLoop, TheSupervisorStopsTheRunAtTheFirstSampleBeyondALimit) {
  SimLoop sim;
  const RigProfile& p = sim.p;
  SimRig& rig = sim.rig;
  SafetySignals& safety = sim.safety;
  RtLoop& loop = sim.loop;
  // 11 A into the wall: 270 N m static, the torsion torque passes its 30 N m limit.
  auto run = constant_run(p.plant, p.period_s, 11.0, 80000);
  run->signals.disturbance_Nm = Signal::constant(0.0);
  Recording rec(recording_channels(rig.channels()), 80000, p.period_s);
  run->recording = &rec;
  const LoopOutcome out = run_offline(loop, *run);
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
  // The trip reached the atomics the API reads, with its tick and value.
  const TripRecord published = safety.trip();
  EXPECT_EQ(published.reason, TripReason::torsion_torque_limit);
  EXPECT_EQ(published.tick, out.trip.tick);
  EXPECT_EQ(published.value, out.trip.value);
}

TEST(RtLoop, IdleTicksWriteZeroAndTheSupervisorWatches) {
  CountingRig rig;
  SafetySignals safety;
  Supervisor supervisor(params_for(wide_limits(), rig.period_s()), safety);
  RtLoop loop(rig, supervisor, nullptr, false);
  for (int k = 0; k < 50; ++k) EXPECT_EQ(loop.tick(std::int64_t{k} * 125'000), TickNext::wait);
  EXPECT_EQ(rig.reads, 50);
  ASSERT_EQ(rig.writes, 50);
  for (const auto& c : rig.commands) {
    EXPECT_EQ(c.iq_ref_A, 0.0);
    EXPECT_EQ(c.tau_d_cmd_Nm, 0.0);
  }
  EXPECT_EQ(loop.state(), RtLoop::State::idle);
  // A limit trips while idle too.
  rig.sensors.tau_s_Nm = 150.0;
  (void)loop.tick(std::int64_t{50} * 125'000);
  EXPECT_EQ(loop.state(), RtLoop::State::tripped);
  EXPECT_EQ(safety.trip().reason, TripReason::torsion_torque_limit);
  EXPECT_EQ(safety.trip().value, 150.0);
}

TEST(RtLoop, AnEstopWhileIdleTripsInTheNextTickAndDeactivatesTheRigOnce) {
  CountingRig rig;
  SafetySignals safety;
  Supervisor supervisor(params_for(wide_limits(), rig.period_s()), safety);
  RtLoop loop(rig, supervisor, nullptr, false);
  (void)loop.tick(0);
  safety.estop.store(true);
  (void)loop.tick(125'000);
  EXPECT_EQ(safety.trip().reason, TripReason::estop);
  EXPECT_EQ(loop.state(), RtLoop::State::tripped);
  EXPECT_EQ(rig.deactivations, 1);  // ramp_time_s = 0: zero at once, then deactivate()
  for (int k = 0; k < 20; ++k) (void)loop.tick(0);
  EXPECT_EQ(rig.deactivations, 1);
  EXPECT_EQ(loop.deactivations(), 1u);
  EXPECT_EQ(rig.commands.back().iq_ref_A, 0.0);
}

TEST(RtLoop, EveryTripDeactivatesTheRigAndAResetReArmsIt) {
  CountingRig rig;
  SafetySignals safety;
  Supervisor supervisor(params_for(wide_limits(), rig.period_s()), safety);
  RtLoop loop(rig, supervisor, nullptr, false);
  const PlantParams plant = load_profile("default").plant;
  for (int trip = 1; trip <= 3; ++trip) {
    // A run that trips on the current limit in its first tick.
    auto run = constant_run(plant, rig.period_s(), 0.0, 100);
    rig.sensors.iq_A = 20.0;
    ASSERT_TRUE(loop.submit(run.get()));
    (void)loop.tick(0);
    PreparedRun* done = loop.take_finished();
    ASSERT_EQ(done, run.get());
    EXPECT_EQ(done->outcome.end, LoopOutcome::End::tripped);
    EXPECT_EQ(done->outcome.trip.reason, TripReason::current_limit);
    (void)loop.tick(0);  // idle: the ramp is done, deactivate()
    EXPECT_EQ(rig.deactivations, trip);
    // The operator's reset: park, activate on this thread, re-arm.
    rig.sensors.iq_A = 0.0;
    std::thread ticker([&] {
      for (int k = 0; k < 10'000'000 && loop.state() != RtLoop::State::parked; ++k) {
        (void)loop.tick(0);
        std::this_thread::yield();
      }
    });
    const bool parked = loop.park(60.0);
    ticker.join();
    ASSERT_TRUE(parked);
    const int reads = rig.reads;
    (void)loop.tick(0);
    EXPECT_EQ(rig.reads, reads) << "a parked loop leaves the rig alone";
    rig.activate();
    loop.rearm();
    (void)loop.tick(0);
    EXPECT_EQ(loop.state(), RtLoop::State::idle);
    EXPECT_EQ(safety.trip().reason, TripReason::none);
  }
  EXPECT_EQ(rig.activations, 3);
}

// The daemon's start: the loop's thread ticks parked while the rig is enabled, then unparks.
TEST(RtLoop, ALoopStartedParkedLeavesTheRigAloneUntilUnparked) {
  CountingRig rig;
  rig.active = false;
  SafetySignals safety;
  Supervisor supervisor(params_for(wide_limits(), rig.period_s()), safety);
  RtLoop loop(rig, supervisor, nullptr, false);
  loop.start_parked();
  EXPECT_EQ(loop.state(), RtLoop::State::parked);
  for (int k = 0; k < 20; ++k) (void)loop.tick(0);
  EXPECT_EQ(rig.reads, 0);
  EXPECT_EQ(rig.writes, 0);
  EXPECT_EQ(loop.state(), RtLoop::State::parked);
  EXPECT_EQ(safety.trip().reason, TripReason::none) << "an inactive rig is not a lost one";
  rig.activate();
  loop.unpark();
  (void)loop.tick(0);
  EXPECT_EQ(loop.state(), RtLoop::State::idle);
  EXPECT_EQ(rig.reads, 1);
  EXPECT_EQ(rig.writes, 1);
  EXPECT_EQ(safety.trip().reason, TripReason::none);
}

TEST(RtLoop, ARunSubmittedOnATrippedRigEndsWithoutATick) {
  CountingRig rig;
  SafetySignals safety;
  Supervisor supervisor(params_for(wide_limits(), rig.period_s()), safety);
  RtLoop loop(rig, supervisor, nullptr, false);
  safety.estop.store(true);
  (void)loop.tick(0);
  auto run = constant_run(load_profile("default").plant, rig.period_s(), 1.0, 100);
  ASSERT_TRUE(loop.submit(run.get()));
  const int writes = rig.writes;
  (void)loop.tick(0);
  ASSERT_EQ(loop.take_finished(), run.get());
  EXPECT_EQ(run->outcome.end, LoopOutcome::End::tripped);
  EXPECT_EQ(run->outcome.ticks, 0u);
  EXPECT_EQ(rig.writes, writes + 1);
  EXPECT_EQ(rig.commands.back().iq_ref_A, 0.0);
}

TEST(RtLoop, EveryRunEndsThroughTheRampToZero) {
  CountingRig rig;
  SafetySignals safety;
  SupervisorParams sp = params_for(wide_limits(), rig.period_s());
  sp.ramp_time_s = 4 * rig.period_s();  // four ticks
  Supervisor supervisor(sp, safety);
  RtLoop loop(rig, supervisor, nullptr, false);
  auto run = constant_run(load_profile("default").plant, rig.period_s(), 2.0, 10);
  ASSERT_TRUE(loop.submit(run.get()));
  for (int k = 0; k < 10; ++k) EXPECT_EQ(loop.tick(0), k < 9 ? TickNext::go : TickNext::wait);
  ASSERT_EQ(loop.take_finished(), run.get());
  EXPECT_EQ(run->outcome.end, LoopOutcome::End::completed);
  EXPECT_EQ(run->outcome.ticks, 10u);
  for (int k = 0; k < 6; ++k) (void)loop.tick(0);
  ASSERT_EQ(rig.commands.size(), 16u);
  EXPECT_EQ(rig.commands[9].iq_ref_A, 2.0);
  EXPECT_EQ(rig.commands[9].tau_d_cmd_Nm, 0.5);
  const double expected[] = {1.5, 1.0, 0.5, 0.0, 0.0, 0.0};
  for (int k = 0; k < 6; ++k) {
    EXPECT_DOUBLE_EQ(rig.commands[10 + k].iq_ref_A, expected[k]) << k;
    EXPECT_DOUBLE_EQ(rig.commands[10 + k].tau_d_cmd_Nm, expected[k] / 4.0) << k;
  }
}

TEST(RtLoop, AnAbortEndsTheRunAtTheNextTickWithZero) {
  CountingRig rig;
  SafetySignals safety;
  Supervisor supervisor(params_for(wide_limits(), rig.period_s()), safety);
  RtLoop loop(rig, supervisor, nullptr, false);
  auto run = constant_run(load_profile("default").plant, rig.period_s(), 2.0, 1000);
  ASSERT_TRUE(loop.submit(run.get()));
  for (int k = 0; k < 5; ++k) (void)loop.tick(0);
  run->abort.store(true);
  EXPECT_EQ(loop.tick(0), TickNext::wait);
  ASSERT_EQ(loop.take_finished(), run.get());
  EXPECT_EQ(run->outcome.end, LoopOutcome::End::aborted);
  EXPECT_EQ(run->outcome.ticks, 5u);
  EXPECT_EQ(rig.commands.back().iq_ref_A, 0.0);
  EXPECT_EQ(loop.state(), RtLoop::State::idle);
}

// A sink whose queue is full until it has been waited for: fast mode waits, never drops.
class FullSink final : public TickSink {
 public:
  bool emit(const TickSample&, std::span<const double> row,
            const PreparedRun* run) noexcept override {
    if (run == nullptr) return true;
    ++emitted;
    columns = row.size();
    const bool room = waits > emitted - 1;
    if (!room) ++lost;
    return room;
  }
  void wait_for_room(const std::atomic<bool>&) noexcept override { ++waits; }
  int emitted = 0;
  int waits = 0;
  int lost = 0;
  std::size_t columns = 0;
};

TEST(RtLoop, FastModeWaitsForTheSinkAndPacedModeCountsWhatItLost) {
  const PlantParams plant = load_profile("default").plant;
  for (const bool fast : {true, false}) {
    CountingRig rig;
    SafetySignals safety;
    Supervisor supervisor(params_for(wide_limits(), rig.period_s()), safety);
    FullSink sink;
    RtLoop loop(rig, supervisor, &sink, fast);
    auto run = constant_run(plant, rig.period_s(), 1.0, 20);
    (void)run_offline(loop, *run);
    EXPECT_EQ(sink.emitted, 20);
    EXPECT_EQ(sink.columns, kTickChannels.size());
    EXPECT_EQ(run->outcome.lost_samples, fast ? 0u : 20u) << (fast ? "fast" : "paced");
  }
}

}  // namespace
}  // namespace jointrig
