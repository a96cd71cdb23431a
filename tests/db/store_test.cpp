#include "db/store.hpp"

#include <gtest/gtest.h>

#include <bit>
#include <cmath>
#include <cstring>
#include <limits>

namespace jointrig::db {
namespace {

using S = ExperimentStatus;

TEST(Store, ExperimentsQueueInSubmissionOrder) {
  Store store(":memory:");
  EXPECT_EQ(store.journal_mode(), "memory");
  const auto a = store.add_experiment({"step", "{}", "alice", {}});
  const auto b = store.add_experiment({"frf", "{}", "bob", {}});
  const auto c = store.add_experiment({"contact", "{}", "carol", {}});
  const auto q = store.queue();
  ASSERT_EQ(q.size(), 3u);
  EXPECT_EQ(q[0].id, a);
  EXPECT_EQ(q[1].id, b);
  EXPECT_EQ(q[2].id, c);
  EXPECT_EQ(q[2].queue_position, 2);
  const ExperimentRecord r = store.experiment(b);
  EXPECT_EQ(r.type, "frf");
  EXPECT_EQ(r.submitted_by, "bob");
  EXPECT_EQ(r.status, S::queued);
  EXPECT_EQ(r.created_at.size(), std::string("2026-01-31T12:00:00.000Z").size());
  EXPECT_TRUE(r.started_at.empty());
}

// Filters, paging and the total are done by the database: newest first.
TEST(Store, ExperimentPageFiltersAndPages) {
  Store store(":memory:");
  std::vector<std::int64_t> ids;
  ids.reserve(7);
  for (int i = 0; i < 7; ++i) {
    ids.push_back(store.add_experiment({i % 2 == 0 ? "step" : "frf", "{}", "", {}}));
  }
  ASSERT_TRUE(store.transition(ids[0], S::queued, S::cancelled));
  ASSERT_TRUE(store.transition(ids[2], S::queued, S::cancelled));

  auto page = store.experiment_page({});
  EXPECT_EQ(page.total, 7);
  ASSERT_EQ(page.items.size(), 7u);
  EXPECT_EQ(page.items.front().id, ids[6]);
  EXPECT_EQ(page.items.back().id, ids[0]);

  page = store.experiment_page({std::nullopt, std::string("step"), 2, 1});
  EXPECT_EQ(page.total, 4);  // ids 0, 2, 4, 6
  ASSERT_EQ(page.items.size(), 2u);
  EXPECT_EQ(page.items[0].id, ids[4]);
  EXPECT_EQ(page.items[1].id, ids[2]);

  page = store.experiment_page({S::cancelled, std::string("step"), 50, 0});
  EXPECT_EQ(page.total, 2);
  ASSERT_EQ(page.items.size(), 2u);
  EXPECT_EQ(page.items[0].id, ids[2]);

  page = store.experiment_page({S::queued, std::string("frf"), 50, 10});
  EXPECT_EQ(page.total, 3);
  EXPECT_TRUE(page.items.empty());
  EXPECT_EQ(store.experiment_page({std::nullopt, std::string("warp"), 50, 0}).total, 0);
}

// The revision grows with every write and only then, so that derived data may be cached.
TEST(Store, RevisionGrowsWithEveryWriteAndOnlyThen) {
  Store store(":memory:");
  const std::int64_t r0 = store.revision();
  const auto id = store.add_experiment({"step", "{}", "", {}});
  const std::int64_t r1 = store.revision();
  EXPECT_GT(r1, r0);
  (void)store.experiment_page({});
  (void)store.experiment(id);
  (void)store.queue();
  EXPECT_EQ(store.revision(), r1);
  const auto run = *store.start_experiment(id, {});
  const std::int64_t r2 = store.revision();
  EXPECT_GT(r2, r1);
  store.write_chunks({{run, "tau_s_Nm", 0, 0, 125e-6, {1.0, 2.0}}});
  EXPECT_GT(store.revision(), r2);
  const std::int64_t r3 = store.revision();
  EXPECT_FALSE(store.transition(id, S::queued, S::cancelled));  // refused: nothing written
  EXPECT_EQ(store.revision(), r3);
}

TEST(Store, UnknownExperimentIsNotFound) {
  Store store(":memory:");
  EXPECT_THROW((void)store.experiment(42), NotFound);
  EXPECT_FALSE(store.find_experiment(42).has_value());
  EXPECT_THROW((void)store.run(7), NotFound);
}

TEST(Store, TransitionHappensOnlyFromTheExpectedState) {
  Store store(":memory:");
  const auto a = store.add_experiment({"step", "{}", "", {}});
  const auto b = store.add_experiment({"step", "{}", "", {}});
  EXPECT_FALSE(store.transition(a, S::running, S::completed));  // not running
  EXPECT_EQ(store.experiment(a).status, S::queued);

  const auto run = store.start_experiment(a, {"{\"K\": 1}", "profile", "v1", 9});
  ASSERT_TRUE(run.has_value());
  EXPECT_FALSE(store.start_experiment(a, {}).has_value());  // not queued any more
  ExperimentRecord r = store.experiment(a);
  EXPECT_EQ(r.status, S::running);
  EXPECT_FALSE(r.started_at.empty());
  EXPECT_FALSE(r.queue_position.has_value());
  EXPECT_EQ(store.queue().front().id, b);
  EXPECT_EQ(store.queue().front().queue_position, 0);  // renumbered

  EXPECT_TRUE(store.transition(a, S::running, S::failed, "plant diverged"));
  r = store.experiment(a);
  EXPECT_EQ(r.status, S::failed);
  EXPECT_EQ(r.message, "plant diverged");
  EXPECT_FALSE(r.finished_at.empty());
  EXPECT_FALSE(store.run(*run).finished_at.empty());  // the run was closed with it
  EXPECT_EQ(store.run(*run).info.seed, 9u);
  EXPECT_EQ(store.run(*run).info.gains_json, "{\"K\": 1}");

  const auto events = store.events();
  ASSERT_GE(events.size(), 2u);
  EXPECT_EQ(events.front().kind, "transition");
  EXPECT_EQ(events.front().message, "running -> failed: plant diverged");
  EXPECT_EQ(events.front().experiment_id, a);
}

TEST(Store, ReorderQueueNeedsExactlyTheQueuedIds) {
  Store store(":memory:");
  const auto a = store.add_experiment({"step", "{}", "", {}});
  const auto b = store.add_experiment({"step", "{}", "", {}});
  const auto c = store.add_experiment({"step", "{}", "", {}});
  store.reorder_queue({c, a, b});
  auto q = store.queue();
  EXPECT_EQ(q[0].id, c);
  EXPECT_EQ(q[1].id, a);
  EXPECT_EQ(q[2].id, b);
  EXPECT_THROW(store.reorder_queue({c, a}), Conflict);
  EXPECT_THROW(store.reorder_queue({c, a, b, 99}), Conflict);
  q = store.queue();
  EXPECT_EQ(q[0].id, c);  // unchanged by the refused orders
  // A new submission goes to the end.
  const auto d = store.add_experiment({"step", "{}", "", {}});
  EXPECT_EQ(store.queue().back().id, d);
  EXPECT_EQ(store.queue().back().queue_position, 3);
}

TEST(Store, InterruptRunningMarksEveryRunningExperiment) {
  Store store(":memory:");
  const auto a = store.add_experiment({"step", "{}", "", {}});
  const auto b = store.add_experiment({"step", "{}", "", {}});
  store.start_experiment(a, {});
  EXPECT_EQ(store.interrupt_running("daemon restarted"), (std::vector<std::int64_t>{a}));
  EXPECT_EQ(store.experiment(a).status, S::interrupted);
  EXPECT_EQ(store.experiment(a).message, "daemon restarted");
  EXPECT_EQ(store.experiment(b).status, S::queued);
  EXPECT_TRUE(store.interrupt_running("again").empty());
}

// 1.0 is 0x3FF0000000000000: little-endian bytes 00 .. 00 F0 3F, whatever the host order.
TEST(Store, BlobEncodingIsLittleEndianFloat64) {
  const std::string bytes = encode_float64_le({1.0, -2.0});
  ASSERT_EQ(bytes.size(), 16u);
  const unsigned char expected[16] = {0, 0, 0, 0, 0, 0, 0xF0, 0x3F, 0, 0, 0, 0, 0, 0, 0, 0xC0};
  EXPECT_EQ(std::memcmp(bytes.data(), expected, 16), 0);
  EXPECT_THROW(decode_float64_le(bytes.data(), 15), std::runtime_error);
}

TEST(Store, ChunkedSamplesRoundTripBitExact) {
  Store store(":memory:");
  const auto e = store.add_experiment({"step", "{}", "", {}});
  const auto run = *store.start_experiment(e, {});
  std::vector<double> special = {0.0,
                                 -0.0,
                                 std::numeric_limits<double>::denorm_min(),
                                 std::numeric_limits<double>::max(),
                                 -std::numeric_limits<double>::infinity(),
                                 std::bit_cast<double>(std::uint64_t{0x7FF8DEADBEEF0001}),  // NaN
                                 1.0 / 3.0};
  std::vector<double> second(1000);
  for (std::size_t i = 0; i < second.size(); ++i) second[i] = std::sin(0.001 * i) * 1e-3;
  store.write_chunks({{run, "tau_s_Nm", 0, 0, 125e-6, special},
                      {run, "tau_s_Nm", 1, 7, 125e-6, second},
                      {run, "iq_A", 0, 0, 125e-6, {1.5}}});
  const auto chunks = store.chunks(run, "tau_s_Nm");
  ASSERT_EQ(chunks.size(), 2u);
  EXPECT_EQ(chunks[1].first_sample, 7);
  EXPECT_EQ(chunks[1].period_s, 125e-6);
  ASSERT_EQ(chunks[0].data.size(), special.size());
  for (std::size_t i = 0; i < special.size(); ++i) {
    EXPECT_EQ(std::bit_cast<std::uint64_t>(chunks[0].data[i]),
              std::bit_cast<std::uint64_t>(special[i]))
        << i;
  }
  EXPECT_EQ(std::memcmp(chunks[1].data.data(), second.data(), second.size() * sizeof(double)), 0);
  EXPECT_EQ(store.channels(run), (std::vector<std::string>{"iq_A", "tau_s_Nm"}));
}

TEST(Store, AFailedChunkBatchWritesNothing) {
  Store store(":memory:");
  const auto e = store.add_experiment({"step", "{}", "", {}});
  const auto run = *store.start_experiment(e, {});
  store.write_chunks({{run, "iq_A", 0, 0, 1e-3, {1.0}}});
  // The second chunk repeats a primary key: the whole batch must roll back.
  EXPECT_THROW(
      store.write_chunks({{run, "iq_A", 1, 1, 1e-3, {2.0}}, {run, "iq_A", 0, 0, 1e-3, {3.0}}}),
      SQLite::Exception);
  const auto chunks = store.chunks(run, "iq_A");
  ASSERT_EQ(chunks.size(), 1u);
  EXPECT_EQ(chunks[0].data, std::vector<double>{1.0});
  // A chunk for a run that does not exist violates the foreign key.
  EXPECT_THROW(store.write_chunks({{run + 100, "iq_A", 0, 0, 1e-3, {1.0}}}), SQLite::Exception);
}

TEST(Store, MetricsTimingTripsAndSettingsRoundTrip) {
  Store store(":memory:");
  const auto e = store.add_experiment({"step", "{}", "", {}});
  const auto run = *store.start_experiment(e, {});
  EXPECT_FALSE(store.metrics(run).has_value());
  store.set_metrics(run, R"({"rise_time_s": 0.012})");
  EXPECT_EQ(store.metrics(run), R"({"rise_time_s": 0.012})");

  TimingRecord t{80000, 2, 3000, 9000, 15000, 40000, 1200, 1800, 2500, 9000, 79990, 10, {}};
  store.set_timing(run, t);
  EXPECT_EQ(store.timing(run), t);
  EXPECT_FALSE(store.timing(run)->rig_health.has_value());  // a rig without a bus: none

  // A CAN rig's run: its bus health round-trips with the timing, every field.
  RigHealthRecord h;
  h.periods = 8000;
  h.complete_periods = 7990;
  h.frames_sent = 40001;
  h.frames_received = 39950;
  h.missing_frames = 12;
  h.late_frames = 3;
  h.send_failures = 1;
  h.error_frames = 2;
  h.bus_state_end = "error_warning";
  h.bus_state_worst = "error_passive";
  h.tx_error_counter_max = 130;
  h.rx_error_counter_max = 97;
  h.bus_load = 0.4375;
  h.bitrate_bit_s = 1e6;
  t.rig_health = h;
  store.set_timing(run, t);
  EXPECT_EQ(store.timing(run), t);
  // Writing the timing again without it removes it.
  t.rig_health.reset();
  store.set_timing(run, t);
  EXPECT_EQ(store.timing(run), t);

  store.add_trip({run, "torsion_torque_limit", 1234, 30.5, {}});
  const auto trips = store.trips(run);
  ASSERT_EQ(trips.size(), 1u);
  EXPECT_EQ(trips[0].reason, "torsion_torque_limit");
  EXPECT_EQ(trips[0].tick, 1234u);
  EXPECT_EQ(trips[0].value, 30.5);
  EXPECT_FALSE(trips[0].time.empty());
  EXPECT_EQ(store.events().front().kind, "trip");
  EXPECT_EQ(store.events().front().experiment_id, e);

  EXPECT_FALSE(store.setting("queue.paused").has_value());
  store.set_setting("queue.paused", "true");
  store.set_setting("queue.paused", "false");
  EXPECT_EQ(store.setting("queue.paused"), "false");
}

TEST(Store, StatusNamesRoundTrip) {
  for (const auto s :
       {S::queued, S::running, S::completed, S::failed, S::tripped, S::cancelled, S::interrupted}) {
    EXPECT_EQ(parse_status(to_string(s)), s);
  }
  EXPECT_THROW(parse_status("done"), std::invalid_argument);
  EXPECT_FALSE(is_final(S::running));
  EXPECT_TRUE(is_final(S::interrupted));
}

}  // namespace
}  // namespace jointrig::db
