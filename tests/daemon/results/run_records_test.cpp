#include "daemon/results/run_records.hpp"

#include <gtest/gtest.h>

#include "db/store.hpp"
#include "rigs/profile/profile.hpp"
#include "tests/support/profile_text.hpp"

namespace jointrig {
namespace {

// A run's figures from the loop's own statistics reach the store unchanged.
TEST(RunRecords, TimingAndTripOfARunAreStoredAsMeasured) {
  TimingStats stats;
  stats.record(90'000, 5'000);
  stats.begin_run();
  for (int i = 1; i <= 100; ++i) stats.record(std::int64_t{i} * 1'000, 300);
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

// A run whose timing crossed the profile's [timing] thresholds carries a warning with its
// overruns and worst wake-up (the run of issue 11: 669 overruns, 14.9 ms); one within them none.
TEST(RunRecords, DegradedTimingGivesAWarningWithOverrunsAndWorstWakeup) {
  const RigProfile profile = load_profile("default");
  EXPECT_EQ(profile.timing.warn_overruns, 0u);
  EXPECT_EQ(profile.timing.warn_worst_wakeup_s, profile.period_s);  // the default
  TimingSummary t;
  t.ticks = 480'000;
  t.overruns = 669;
  t.wake_latency.max_ns = 14'900'000;
  const auto w = timing_warning(t, profile.timing);
  ASSERT_TRUE(w.has_value());
  EXPECT_EQ(w->at("code").as_string(), "timing_degraded");
  EXPECT_EQ(w->at("overruns").as_uint64(), 669u);
  EXPECT_DOUBLE_EQ(w->at("worst_wakeup_s").as_double(), 14.9e-3);
  EXPECT_NE(std::string(w->at("message").as_string()).find("669 overruns"), std::string::npos);
  // Within the thresholds: no warning.
  TimingThresholds loose;
  loose.warn_overruns = 1000;
  loose.warn_worst_wakeup_s = 0.02;
  EXPECT_FALSE(timing_warning(t, loose).has_value());
  // Either crossing warns.
  loose.warn_overruns = 100;
  EXPECT_TRUE(timing_warning(t, loose).has_value());
  // A profile sets them; a bad value is an error naming the key.
  const std::string base = test::minimal_profile_toml();
  const RigProfile set =
      parse_profile(base + "[timing]\nwarn_overruns = 10\nwarn_worst_wakeup_s = 5e-4\n", "t");
  EXPECT_EQ(set.timing.warn_overruns, 10u);
  EXPECT_EQ(set.timing.warn_worst_wakeup_s, 5e-4);
  try {
    (void)parse_profile(base + "[timing]\nwarn_worst_wakeup_s = -1\n", "t");
    ADD_FAILURE() << "a negative threshold accepted";
  } catch (const ProfileError& e) {
    EXPECT_NE(std::string(e.what()).find("timing.warn_worst_wakeup_s"), std::string::npos)
        << e.what();
  }
}

}  // namespace
}  // namespace jointrig
