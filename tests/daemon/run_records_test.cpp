#include "daemon/run_records.hpp"

#include <gtest/gtest.h>

#include "db/store.hpp"

namespace jointrig {
namespace {

// A run's figures from the loop's own statistics reach the store unchanged.
TEST(RunRecords, TimingAndTripOfARunAreStoredAsMeasured) {
  TimingStats stats;
  stats.record(90'000, 5'000);
  stats.begin_run();
  for (int i = 1; i <= 100; ++i) stats.record(i * 1'000, 300);
  stats.record_overrun();
  const db::TimingRecord t = timing_record(stats.report().run);
  EXPECT_EQ(t.ticks, 100u);
  EXPECT_EQ(t.overruns, 1u);
  EXPECT_EQ(t.latency_p50_ns, 50'000);
  EXPECT_EQ(t.latency_p99_ns, 99'000);
  EXPECT_EQ(t.latency_max_ns, 100'000);
  EXPECT_EQ(t.compute_max_ns, 300);

  SafetySignals signals;
  Supervisor supervisor(SupervisorParams::for_limits({12, 30, 10, -3.2, 3.2, 20}, 125e-6), signals);
  Sensors s;
  s.valid = 0xff;
  s.sequence = 1;
  s.tau_s_Nm = -30.25;
  supervisor.check(s, RigStatus::ok, 0, 812);
  const db::TripRecord trip = trip_record(supervisor.trip());
  EXPECT_EQ(trip.reason, "torsion_torque_limit");
  EXPECT_EQ(trip.tick, 812u);
  EXPECT_EQ(trip.value, -30.25);

  db::Store store(":memory:");
  const auto run = *store.start_experiment(store.add_experiment({"step", "{}", "", {}}), {});
  store.set_timing(run, t);
  EXPECT_EQ(store.timing(run), t);
}

}  // namespace
}  // namespace jointrig
