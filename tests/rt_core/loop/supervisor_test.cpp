#include "rt_core/loop/supervisor.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <random>

#include "tests/support/alloc_counter.hpp"

namespace jointrig {
namespace {

constexpr double kTs = 125e-6;
constexpr std::int64_t kTickNs = 125'000;

Limits limits() {
  Limits l;
  l.current_A = 12.0;
  l.torsion_torque_Nm = 30.0;
  l.load_velocity_rad_s = 10.0;
  l.load_angle_min_rad = -3.2;
  l.load_angle_max_rad = 3.2;
  l.disturbance_torque_Nm = 20.0;
  return l;
}

constexpr std::uint32_t kAll = 0xffu;

// Drives a supervisor tick by tick with fresh, valid frames and a live heartbeat.
struct Harness {
  explicit Harness(SupervisorParams p = SupervisorParams::for_limits(limits(), kTs))
      : supervisor(p, signals) {}

  Sensors frame() {
    Sensors s;
    s.valid = kAll;
    s.sequence = ++sequence;
    return s;
  }
  // One tick: check, a controller that commands `command`, limit. Returns the written command.
  Actuation tick(const Sensors& s, Actuation command = {5.0, 2.0},
                 RigStatus status = RigStatus::ok) {
    signals.heartbeat.fetch_add(1);
    ok = supervisor.check(s, status, now_ns, k);
    const Actuation out = supervisor.limit(ok ? command : Actuation{});
    ++k;
    now_ns += kTickNs;
    return out;
  }
  Actuation tick() { return tick(frame()); }

  SafetySignals signals;
  Supervisor supervisor;
  std::uint64_t sequence = 0;
  std::uint64_t k = 0;
  std::int64_t now_ns = 1'000'000'000;
  bool ok = true;
};

void expect_zero(const Actuation& a) {
  EXPECT_EQ(a.iq_ref_A, 0.0);
  EXPECT_EQ(a.tau_d_cmd_Nm, 0.0);
}

struct LimitCase {
  const char* name;
  void (*breach)(Sensors&);
  void (*at_limit)(Sensors&);
  TripReason reason;
  double value;
};

const LimitCase kLimitCases[] = {
    {"current", [](Sensors& s) { s.iq_A = -12.01; }, [](Sensors& s) { s.iq_A = 12.0; },
     TripReason::current_limit, -12.01},
    {"torsion", [](Sensors& s) { s.tau_s_Nm = 30.5; }, [](Sensors& s) { s.tau_s_Nm = -30.0; },
     TripReason::torsion_torque_limit, 30.5},
    {"velocity", [](Sensors& s) { s.omega_l_rad_s = -10.2; },
     [](Sensors& s) { s.omega_l_rad_s = 10.0; }, TripReason::load_velocity_limit, -10.2},
    {"angle", [](Sensors& s) { s.theta_l_rad = 3.21; }, [](Sensors& s) { s.theta_l_rad = -3.2; },
     TripReason::load_angle_window, 3.21},
    {"disturbance", [](Sensors& s) { s.tau_d_Nm = 20.1; }, [](Sensors& s) { s.tau_d_Nm = -20.0; },
     TripReason::disturbance_torque_limit, 20.1},
};

// The tick that reads a breach is the tick that trips and writes zero.
TEST(Supervisor, EveryLimitTripsInTheTickOfTheBreachAndZeroesActuation) {
  for (const auto& c : kLimitCases) {
    SCOPED_TRACE(c.name);
    Harness h;
    for (int i = 0; i < 100; ++i) {
      Sensors s = h.frame();
      c.at_limit(s);  // exactly at the limit is allowed
      const Actuation out = h.tick(s);
      ASSERT_TRUE(h.ok);
      EXPECT_EQ(out.iq_ref_A, 5.0);
    }
    Sensors s = h.frame();
    c.breach(s);
    const std::uint64_t breach_tick = h.k;
    expect_zero(h.tick(s));
    EXPECT_FALSE(h.ok);
    EXPECT_EQ(h.supervisor.trip().reason, c.reason);
    EXPECT_EQ(h.supervisor.trip().tick, breach_tick);
    EXPECT_EQ(h.supervisor.trip().value, c.value);
    EXPECT_EQ(h.signals.trip_reason.load(), c.reason);
    EXPECT_EQ(h.signals.trip_tick.load(), breach_tick);
  }
}

TEST(Supervisor, OptionalChannelsAreCheckedOnlyWhenValid) {
  Harness h;
  Sensors s = h.frame();
  s.valid &= ~(static_cast<std::uint32_t>(Channel::load_velocity) |
               static_cast<std::uint32_t>(Channel::load_angle) |
               static_cast<std::uint32_t>(Channel::disturbance_torque));
  s.omega_l_rad_s = 100.0;
  s.theta_l_rad = 10.0;
  s.tau_d_Nm = 100.0;
  h.tick(s);
  EXPECT_TRUE(h.ok);
}

TEST(Supervisor, EstopZeroesActuationWithinOneTick) {
  Harness h;
  for (int i = 0; i < 10; ++i) EXPECT_EQ(h.tick().iq_ref_A, 5.0);
  h.signals.estop.store(true);  // from another thread, between two ticks
  expect_zero(h.tick());
  EXPECT_EQ(h.supervisor.trip().reason, TripReason::estop);
  EXPECT_EQ(h.supervisor.trip().tick, 10u);
}

TEST(Supervisor, TripIsLatchedUntilResetAndKeepsItsFirstReason) {
  Harness h;
  h.tick();
  Sensors bad = h.frame();
  bad.tau_s_Nm = 31.0;
  h.tick(bad);
  ASSERT_EQ(h.supervisor.trip().reason, TripReason::torsion_torque_limit);
  // Healthy frames, new heartbeats, a later e-stop: nothing but reset() clears or overwrites it.
  for (int i = 0; i < 1000; ++i) expect_zero(h.tick());
  h.signals.estop.store(true);
  expect_zero(h.tick());
  h.signals.estop.store(false);
  expect_zero(h.tick());
  EXPECT_FALSE(h.ok);
  EXPECT_EQ(h.supervisor.trip().reason, TripReason::torsion_torque_limit);
  EXPECT_EQ(h.supervisor.trip().tick, 1u);

  h.supervisor.reset();
  EXPECT_FALSE(h.supervisor.tripped());
  EXPECT_EQ(h.signals.trip_reason.load(), TripReason::none);
  EXPECT_EQ(h.tick().iq_ref_A, 5.0);
  EXPECT_TRUE(h.ok);
}

TEST(Supervisor, ResetRequestFromAnotherThreadAppliesAtTheNextCheck) {
  Harness h;
  h.signals.estop.store(true);
  h.tick();
  ASSERT_TRUE(h.supervisor.tripped());
  h.signals.reset_requests.fetch_add(1);
  expect_zero(h.tick());  // e-stop still held: the reset is applied and it trips again
  EXPECT_EQ(h.supervisor.trip().reason, TripReason::estop);
  EXPECT_EQ(h.supervisor.trip().tick, 1u);
  h.signals.estop.store(false);
  h.signals.reset_requests.fetch_add(1);
  EXPECT_EQ(h.tick().iq_ref_A, 5.0);
}

TEST(Supervisor, StaleFramesTripAsRigLostAfterTheConfiguredTicks) {
  SupervisorParams p = SupervisorParams::for_limits(limits(), kTs);
  p.stale_ticks = 5;
  Harness h(p);
  Sensors s = h.frame();
  h.tick(s);
  // A few repeated frames are tolerated...
  for (int i = 0; i < 4; ++i) h.tick(s);
  EXPECT_TRUE(h.ok);
  h.tick();  // ...and a fresh one restarts the count
  for (int i = 0; i < 4; ++i) h.tick(h.frame(), {}, RigStatus::stale);
  EXPECT_TRUE(h.ok);
  s = h.frame();
  h.tick(s);
  for (int i = 0; i < 4; ++i) h.tick(s);
  EXPECT_TRUE(h.ok);
  const std::uint64_t fifth = h.k;
  expect_zero(h.tick(s));
  EXPECT_EQ(h.supervisor.trip().reason, TripReason::rig_lost);
  EXPECT_EQ(h.supervisor.trip().tick, fifth);
}

TEST(Supervisor, MissingRequiredChannelOrNonFiniteValueTripsAsSensorInvalid) {
  {
    Harness h;
    Sensors s = h.frame();
    s.valid &= ~static_cast<std::uint32_t>(Channel::torsion_torque);
    expect_zero(h.tick(s));
    EXPECT_EQ(h.supervisor.trip().reason, TripReason::sensor_invalid);
    EXPECT_EQ(h.supervisor.trip().value, static_cast<double>(Channel::torsion_torque));
  }
  {
    Harness h;
    Sensors s = h.frame();
    s.a_l_rad_s2 = std::nan("");  // an optional channel, but flagged valid
    h.tick(s);
    EXPECT_EQ(h.supervisor.trip().reason, TripReason::sensor_invalid);
  }
}

TEST(Supervisor, RigFaultTrips) {
  Harness h;
  h.tick(h.frame(), {5.0, 0.0}, RigStatus::fault);
  EXPECT_EQ(h.supervisor.trip().reason, TripReason::rig_fault);
}

TEST(Supervisor, WatchdogTripsWhenTheHeartbeatStopsForTheTimeout) {
  SupervisorParams p = SupervisorParams::for_limits(limits(), kTs);
  p.watchdog_timeout_s = 0.01;  // 80 ticks
  SafetySignals signals;
  Supervisor sup(p, signals);
  std::int64_t now = 0;
  std::uint64_t seq = 0;
  auto step = [&](std::uint64_t k) {
    Sensors s;
    s.valid = kAll;
    s.sequence = ++seq;
    return sup.check(s, RigStatus::ok, now, k);
  };
  std::uint64_t k = 0;
  // Between runs the watchdog is disarmed: no heartbeat, no trip.
  for (; k < 200; ++k, now += kTickNs) ASSERT_TRUE(step(k)) << k;
  sup.begin_run(true);  // armed for the run
  // A heartbeat every 50 ticks (6.25 ms) keeps it quiet.
  for (; k < 1000; ++k, now += kTickNs) {
    if (k % 50 == 0) signals.heartbeat.fetch_add(1);
    ASSERT_TRUE(step(k)) << k;
  }
  // Last beat at k = 950 (t = 950 Ts); silence trips at the first tick more than 10 ms later.
  for (; k < 2000 && step(k); ++k, now += kTickNs) {
  }
  EXPECT_EQ(sup.trip().reason, TripReason::watchdog);
  EXPECT_EQ(sup.trip().tick, 950u + 81u);
}

TEST(Supervisor, WatchdogCanBeDisabled) {
  SupervisorParams p = SupervisorParams::for_limits(limits(), kTs);
  p.watchdog_timeout_s = 0.0;
  SafetySignals signals;
  Supervisor sup(p, signals);
  sup.begin_run(true);
  Sensors s;
  s.valid = kAll;
  for (std::uint64_t k = 0; k < 100; ++k) {
    s.sequence = k + 1;
    EXPECT_TRUE(sup.check(s, RigStatus::ok, static_cast<std::int64_t>(k) * 1'000'000'000, k));
  }
}

// end_run() disarms the watchdog: between runs a silent scheduler trips nothing.
TEST(Supervisor, TheWatchdogWatchesRunsOnly) {
  SupervisorParams p = SupervisorParams::for_limits(limits(), kTs);
  p.watchdog_timeout_s = 0.01;
  SafetySignals signals;
  Supervisor sup(p, signals);
  Sensors s;
  s.valid = kAll;
  std::uint64_t k = 0;
  const auto at = [&](std::uint64_t tick) { return static_cast<std::int64_t>(tick) * 125'000; };
  sup.begin_run(true);
  for (; k < 50; ++k) {
    s.sequence = k + 1;
    ASSERT_TRUE(sup.check(s, RigStatus::ok, at(k), k));
  }
  sup.end_run();
  for (; k < 5000; ++k) {
    s.sequence = k + 1;
    ASSERT_TRUE(sup.check(s, RigStatus::ok, at(k), k)) << k;
  }
  // A new run starts its own silence count: no trip before the timeout has passed in the run.
  sup.begin_run(true);
  for (std::uint64_t i = 0; i < 80; ++i, ++k) {
    s.sequence = k + 1;
    ASSERT_TRUE(sup.check(s, RigStatus::ok, at(k), k)) << k;
  }
  for (; k < 6000 && sup.check(s, RigStatus::ok, at(k), k); ++k) s.sequence = k + 2;
  EXPECT_EQ(sup.trip().reason, TripReason::watchdog);
}

TEST(Supervisor, CommandsAreClampedAndANonFiniteCommandTrips) {
  Harness h;
  Actuation out = h.tick(h.frame(), {50.0, -25.0});
  EXPECT_EQ(out.iq_ref_A, 12.0);
  EXPECT_EQ(out.tau_d_cmd_Nm, -20.0);
  EXPECT_TRUE(h.ok);
  out = h.tick(h.frame(), {std::nan(""), 0.0});
  expect_zero(out);
  EXPECT_EQ(h.supervisor.trip().reason, TripReason::command_invalid);
}

TEST(Supervisor, RampTimeRampsTheLastCommandLinearlyToZero) {
  SupervisorParams p = SupervisorParams::for_limits(limits(), kTs);
  p.ramp_time_s = 4 * kTs;
  Harness h(p);
  h.tick(h.frame(), {8.0, -4.0});
  h.signals.estop.store(true);
  const double expected[] = {0.75, 0.5, 0.25, 0.0, 0.0, 0.0};
  for (const double f : expected) {
    const Actuation out = h.tick(h.frame(), {8.0, -4.0});
    EXPECT_DOUBLE_EQ(out.iq_ref_A, 8.0 * f);
    EXPECT_DOUBLE_EQ(out.tau_d_cmd_Nm, -4.0 * f);
  }
}

TEST(Supervisor, CheckAndLimitAllocateNothing) {
  Harness h;
  test::AllocationGuard guard;
  for (int i = 0; i < 1000; ++i) {
    Sensors s = h.frame();
    s.tau_s_Nm = 5.0 * std::sin(i * 0.1);
    h.tick(s);
  }
  h.signals.estop.store(true);
  for (int i = 0; i < 10; ++i) h.tick();
  EXPECT_EQ(guard.allocations(), 0u);
  EXPECT_TRUE(h.supervisor.tripped());
}

TEST(Supervisor, InvalidParamsNameTheField) {
  SafetySignals signals;
  SupervisorParams p = SupervisorParams::for_limits(limits(), kTs);
  p.ramp_time_s = -1.0;
  try {
    Supervisor s(p, signals);
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("supervisor.ramp_time_s"), std::string::npos);
  }
  p = SupervisorParams::for_limits(limits(), kTs);
  p.limits.torsion_torque_Nm = 0.0;
  EXPECT_THROW(Supervisor(p, signals), std::invalid_argument);
}

// --- instability, through the supervisor ---------------------------------------------------

// Runs tau_s(t) through the supervisor for `seconds`; returns the largest |tau_s| it saw before a
// trip (or overall).
double run_torque(Harness& h, double seconds, const std::function<double(double)>& tau) {
  double peak = 0.0;
  const auto n = static_cast<int>(seconds / kTs);
  for (int i = 0; i < n && !h.supervisor.tripped(); ++i) {
    Sensors s = h.frame();
    s.tau_s_Nm = tau(i * kTs);
    h.tick(s);
    if (!h.supervisor.tripped()) peak = std::max(peak, std::abs(s.tau_s_Nm));
  }
  return peak;
}

// tau_s = 0.1 e^(sigma t) sin(w t) around 5 N m, growing by 1.3 per cycle at 40 Hz: the
// supervisor must trip on instability long before the 30 N m limit.
TEST(Supervisor, GrowingTorsionOscillationTripsAsInstabilityBeforeTheLimit) {
  Harness h;
  const double w = 2 * std::numbers::pi * 40.0;
  const double sigma = std::log(1.3) * 40.0;  // growth 1.3 per cycle
  const double peak = run_torque(
      h, 2.0, [&](double t) { return 5.0 + 0.1 * std::exp(sigma * t) * std::sin(w * t); });
  ASSERT_EQ(h.supervisor.trip().reason, TripReason::instability);
  // Detection needs 2 + 4 half-cycles above h = 0.6 N m: about 0.6 * 1.3^3.5 = 1.5 N m of
  // oscillation; allow a factor 2 for the sampling of peaks and the baseline.
  EXPECT_LT(peak - 5.0, 3.0);
  EXPECT_GT(peak - 5.0, 0.6);
}

// A plan may turn the instability trip off for its run (a multisine through the resonance looks
// like a growing oscillation); the next run turns it on again and starts with a clean history,
// and a latched trip survives the start of a run.
TEST(Supervisor, BeginRunSetsTheInstabilityTripPerRunAndKeepsTheLatch) {
  Harness h;
  const double w = 2 * std::numbers::pi * 40.0;
  const double sigma = std::log(1.3) * 40.0;
  const auto growing = [&](double t) { return 5.0 + 0.1 * std::exp(sigma * t) * std::sin(w * t); };
  h.supervisor.begin_run(false);
  const double peak = run_torque(h, 0.35, growing);
  EXPECT_FALSE(h.supervisor.tripped());
  EXPECT_GT(peak - 5.0, 3.0);  // where the enabled detector has tripped (test above)

  h.supervisor.begin_run(true);
  EXPECT_FALSE(h.supervisor.tripped());
  (void)run_torque(h, 2.0, growing);
  ASSERT_EQ(h.supervisor.trip().reason, TripReason::instability);

  h.supervisor.begin_run(true);
  EXPECT_TRUE(h.supervisor.tripped());
  EXPECT_EQ(h.tick().iq_ref_A, 0.0);
  h.supervisor.reset();
  EXPECT_FALSE(h.supervisor.tripped());
}

// A well-damped (zeta = 0.3) 20 N m step response at 300 rad/s with 0.1 N m sensor noise,
// repeated up and down: no trip.
TEST(Supervisor, DampedStepResponsesWithNoiseDoNotTrip) {
  Harness h;
  std::mt19937 rng(42);
  std::normal_distribution<double> noise(0.0, 0.1);
  const double zeta = 0.3;
  const double wn = 300.0;
  const double wd = wn * std::sqrt(1 - zeta * zeta);
  auto step = [&](double t) {
    return 1.0 - std::exp(-zeta * wn * t) *
                     (std::cos(wd * t) + zeta / std::sqrt(1 - zeta * zeta) * std::sin(wd * t));
  };
  run_torque(h, 4.0, [&](double t) {
    const double period = 0.5;  // a step up, then down, every 0.5 s
    const double phase = std::fmod(t, period);
    const bool up = static_cast<int>(t / period) % 2 == 0;
    const double y = up ? 20.0 * step(phase) : 20.0 * (1.0 - step(phase));
    return y + noise(rng);
  });
  EXPECT_FALSE(h.supervisor.tripped()) << to_string(h.supervisor.trip().reason);
}

// Noise alone (0.2 N m rms around 10 N m), and a sustained 8 N m, 20 Hz oscillation with noise:
// neither grows, neither trips.
TEST(Supervisor, NoiseAndSustainedOscillationDoNotTrip) {
  std::mt19937 rng(7);
  std::normal_distribution<double> noise(0.0, 0.2);
  {
    Harness h;
    run_torque(h, 3.0, [&](double) { return 10.0 + noise(rng); });
    EXPECT_FALSE(h.supervisor.tripped());
  }
  {
    Harness h;
    const double w = 2 * std::numbers::pi * 20.0;
    run_torque(h, 3.0, [&](double t) { return 8.0 * std::sin(w * t) + noise(rng); });
    EXPECT_FALSE(h.supervisor.tripped()) << to_string(h.supervisor.trip().reason);
  }
}

TEST(Supervisor, TripReasonNamesAreStable) {
  EXPECT_STREQ(to_string(TripReason::estop), "estop");
  EXPECT_STREQ(to_string(TripReason::torsion_torque_limit), "torsion_torque_limit");
  EXPECT_STREQ(to_string(TripReason::instability), "instability");
  EXPECT_STREQ(to_string(TripReason::rig_lost), "rig_lost");
}

}  // namespace
}  // namespace jointrig
