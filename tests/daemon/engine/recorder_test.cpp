#include "daemon/engine/recorder.hpp"

#include <gtest/gtest.h>

#include <cstring>
#include <memory>
#include <thread>

namespace jointrig {
namespace {

struct Fixture {
  Fixture() { run = *store.start_experiment(store.add_experiment({"step", "{}", "", {}}), {}); }
  static TelemetryFrame frame(std::uint64_t sample) {
    TelemetryFrame f;
    f.sample = sample;
    f.count = 2;
    f.values[0] = 0.001 * static_cast<double>(sample);
    f.values[1] = -static_cast<double>(sample) / 3.0;
    return f;
  }
  db::Store store{":memory:"};
  std::unique_ptr<TelemetryQueue> queue = std::make_unique<TelemetryQueue>();
  std::int64_t run = 0;
};

std::vector<double> concat(const std::vector<db::SampleChunk>& chunks) {
  std::vector<double> all;
  for (const auto& c : chunks) all.insert(all.end(), c.data.begin(), c.data.end());
  return all;
}

TEST(Recorder, CutsFramesIntoChunksAndStoresThemBitExact) {
  Fixture fx;
  Recorder rec(fx.store, *fx.queue, {1000, std::chrono::milliseconds(5)});
  rec.begin_run(fx.run, {"theta_m_rad", "tau_s_Nm"}, 125e-6);
  for (std::uint64_t k = 0; k < 2500; ++k) ASSERT_TRUE(fx.queue->push(Fixture::frame(k)));
  rec.drain();
  EXPECT_EQ(fx.store.chunks(fx.run, "tau_s_Nm").size(), 2u);  // only full chunks so far
  const RecorderStats s = rec.end_run();
  EXPECT_EQ(s.frames, 2500u);
  EXPECT_EQ(s.chunks_written, 6u);  // 3 chunks x 2 channels
  EXPECT_EQ(s.dropped, 0u);
  EXPECT_EQ(s.gaps, 0u);

  const auto chunks = fx.store.chunks(fx.run, "tau_s_Nm");
  ASSERT_EQ(chunks.size(), 3u);
  EXPECT_EQ(chunks[0].first_sample, 0);
  EXPECT_EQ(chunks[1].first_sample, 1000);
  EXPECT_EQ(chunks[2].first_sample, 2000);
  EXPECT_EQ(chunks[2].data.size(), 500u);
  EXPECT_EQ(chunks[2].period_s, 125e-6);
  const auto tau = concat(chunks);
  const auto theta = concat(fx.store.chunks(fx.run, "theta_m_rad"));
  ASSERT_EQ(tau.size(), 2500u);
  for (std::uint64_t k = 0; k < 2500; ++k) {
    const TelemetryFrame f = Fixture::frame(k);
    ASSERT_EQ(std::memcmp(&tau[k], &f.values[1], 8), 0) << k;
    ASSERT_EQ(std::memcmp(&theta[k], &f.values[0], 8), 0) << k;
  }
}

// Samples 100..149 never arrive: the chunk is closed at 99 and the next starts at 150.
TEST(Recorder, AGapInSampleIndicesStartsANewChunkAtTheRightIndex) {
  Fixture fx;
  Recorder rec(fx.store, *fx.queue, {1000, std::chrono::milliseconds(5)});
  rec.begin_run(fx.run, {"a", "b"}, 1e-3);
  for (std::uint64_t k = 0; k < 100; ++k) fx.queue->push(Fixture::frame(k));
  for (std::uint64_t k = 150; k < 200; ++k) fx.queue->push(Fixture::frame(k));
  const RecorderStats s = rec.end_run();
  EXPECT_EQ(s.gaps, 1u);
  EXPECT_EQ(s.frames, 150u);
  const auto chunks = fx.store.chunks(fx.run, "a");
  ASSERT_EQ(chunks.size(), 2u);
  EXPECT_EQ(chunks[0].first_sample, 0);
  EXPECT_EQ(chunks[0].data.size(), 100u);
  EXPECT_EQ(chunks[1].first_sample, 150);
  EXPECT_EQ(chunks[1].data.front(), 0.150);
}

TEST(Recorder, ReportsTheFramesTheTickDroppedOnAFullQueue) {
  Fixture fx;
  Recorder rec(fx.store, *fx.queue);
  rec.begin_run(fx.run, {"a", "b"}, 125e-6);
  const std::uint64_t n = kTelemetryQueueCapacity + 10;
  for (std::uint64_t k = 0; k < n; ++k) fx.queue->push(Fixture::frame(k));  // nobody drains
  const RecorderStats s = rec.end_run();
  EXPECT_EQ(s.dropped, 10u);
  EXPECT_EQ(s.frames, kTelemetryQueueCapacity);
  EXPECT_EQ(concat(fx.store.chunks(fx.run, "a")).size(), kTelemetryQueueCapacity);
}

TEST(Recorder, FramesOutsideARunAndMalformedFramesAreCountedNotStored) {
  Fixture fx;
  Recorder rec(fx.store, *fx.queue);
  fx.queue->push(Fixture::frame(0));
  rec.drain();
  rec.begin_run(fx.run, {"a", "b", "c"}, 1e-3);  // three channels, frames carry two
  fx.queue->push(Fixture::frame(0));
  const RecorderStats s = rec.end_run();
  EXPECT_EQ(s.discarded, 1u);
  EXPECT_EQ(s.malformed, 1u);
  EXPECT_EQ(s.frames, 0u);
  EXPECT_TRUE(fx.store.channels(fx.run).empty());
}

TEST(Recorder, RecorderThreadDrainsAConcurrentProducer) {
  Fixture fx;
  Recorder rec(fx.store, *fx.queue, {512, std::chrono::milliseconds(1)});
  rec.start();
  rec.begin_run(fx.run, {"a", "b"}, 1e-3);
  std::thread producer([&] {
    for (std::uint64_t k = 0; k < 50000;) {
      if (fx.queue->push(Fixture::frame(k))) {
        ++k;
      } else {
        std::this_thread::yield();  // a test producer may wait; the tick never does
      }
    }
  });
  producer.join();
  const RecorderStats s = rec.end_run();
  rec.stop();
  EXPECT_EQ(s.frames, 50000u);  // every accepted push is recorded, in order, without gaps
  EXPECT_EQ(s.gaps, 0u);
  EXPECT_EQ(concat(fx.store.chunks(fx.run, "b")).size(), 50000u);
}

TEST(Recorder, RejectsBadRuns) {
  Fixture fx;
  Recorder rec(fx.store, *fx.queue);
  EXPECT_THROW(
      rec.begin_run(fx.run, std::vector<std::string>(kMaxTelemetryChannels + 1, "x"), 1e-3),
      std::invalid_argument);
  EXPECT_THROW(rec.begin_run(fx.run, {}, 1e-3), std::invalid_argument);
  rec.begin_run(fx.run, {"a"}, 1e-3);
  EXPECT_THROW(rec.begin_run(fx.run, {"a"}, 1e-3), std::logic_error);
}

}  // namespace
}  // namespace jointrig
