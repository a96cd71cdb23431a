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

// A run's bus health is the rig's counters at its end minus those at its start; the state and
// the maxima are the end's (the rig restarts its maxima at the run's start).
TEST(RunRecords, RigHealthIsTheCountsOverTheRun) {
  RigBusHealth start;
  start.periods = 1000;
  start.complete_periods = 998;
  start.frames_sent = 5000;
  start.frames_received = 4990;
  start.missing_frames = 2;
  start.late_frames = 1;
  start.send_failures = 4;
  start.error_frames = 7;
  RigBusHealth end = start;
  end.periods += 350;
  end.complete_periods += 350;
  end.frames_sent += 1750;
  end.frames_received += 1400;
  end.bus_state = "error_active";
  end.worst_bus_state = "error_active";
  end.tx_error_counter_max = 3;
  end.bus_load = 0.42;
  end.bitrate_bit_s = 1e6;
  const db::RigHealthRecord h = rig_health_record(start, end);
  EXPECT_EQ(h.periods, 350u);
  EXPECT_EQ(h.complete_periods, 350u);
  EXPECT_EQ(h.frames_sent, 1750u);
  EXPECT_EQ(h.frames_received, 1400u);
  EXPECT_EQ(h.missing_frames, 0u);
  EXPECT_EQ(h.late_frames, 0u);
  EXPECT_EQ(h.send_failures, 0u);
  EXPECT_EQ(h.error_frames, 0u);
  EXPECT_EQ(h.tx_error_counter_max, 3u);
  EXPECT_EQ(h.bus_load, 0.42);
  EXPECT_EQ(h.bitrate_bit_s, 1e6);
  // A clean bus: no warning, whatever the history before the run.
  EXPECT_FALSE(rig_health_warning(h).has_value());
  const boost::json::object j = rig_health_json(h);
  EXPECT_EQ(j.at("frames_sent").as_uint64(), 1750u);
  EXPECT_EQ(j.at("bus_state_end").as_string(), "error_active");

  // Each kind of trouble warns, with its counts.
  db::RigHealthRecord missing = h;
  missing.missing_frames = 5;
  missing.late_frames = 2;
  const auto w = rig_health_warning(missing);
  ASSERT_TRUE(w.has_value());
  EXPECT_EQ(w->at("code").as_string(), "bus_degraded");
  EXPECT_EQ(w->at("missing_frames").as_uint64(), 5u);
  EXPECT_EQ(w->at("late_frames").as_uint64(), 2u);
  const std::string text(w->at("message").as_string());
  EXPECT_NE(text.find("5 missing and 2 late"), std::string::npos) << text;
  db::RigHealthRecord passive = h;
  passive.bus_state_worst = "error_passive";  // left error-active and came back
  ASSERT_TRUE(rig_health_warning(passive).has_value());
  EXPECT_NE(std::string(rig_health_warning(passive)->at("message").as_string())
                .find("worst error_passive"),
            std::string::npos);
  db::RigHealthRecord failures = h;
  failures.send_failures = 1;
  EXPECT_TRUE(rig_health_warning(failures).has_value());
  db::RigHealthRecord errors = h;
  errors.error_frames = 1;
  EXPECT_TRUE(rig_health_warning(errors).has_value());

  // Since the daemon's start: the counters as they are, no per-run maxima.
  const boost::json::object since = rig_health_since_start_json(end);
  EXPECT_EQ(since.at("frames_sent").as_uint64(), 6750u);
  EXPECT_EQ(since.at("missing_frames").as_uint64(), 2u);
  EXPECT_TRUE(since.at("tx_error_counter_max").is_null());
  EXPECT_TRUE(since.at("bus_state_worst").is_null());
}

// The timing's JSON carries the bus health, null for a rig without a bus.
TEST(RunRecords, TimingJsonHasTheRigHealthOrNull) {
  db::TimingRecord t;
  EXPECT_TRUE(timing_json(t).at("rig_health").is_null());
  t.rig_health = db::RigHealthRecord{};
  t.rig_health->frames_sent = 9;
  EXPECT_EQ(timing_json(t).at("rig_health").at("frames_sent").as_uint64(), 9u);
}

}  // namespace
}  // namespace jointrig
