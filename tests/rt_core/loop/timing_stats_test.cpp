#include "rt_core/loop/timing_stats.hpp"

#include <gtest/gtest.h>

#include "tests/support/alloc_counter.hpp"

namespace jointrig {
namespace {

// 1000 samples at 1, 2, ..., 1000 us (+0.7 us): the q-quantile is the sample of rank ceil(q n),
// read as the lower edge of its 1 us bin.
TEST(Histogram, PercentilesAreTheRankedSampleFlooredToTheBin) {
  Histogram h(1000, 2000);
  for (int k = 1000; k >= 1; --k) h.record(k * 1000 + 700);
  const HistogramSnapshot s = h.snapshot();
  EXPECT_EQ(s.count, 1000u);
  EXPECT_EQ(s.percentile(0.5), 500'000);
  EXPECT_EQ(s.percentile(0.99), 990'000);
  EXPECT_EQ(s.percentile(0.999), 999'000);
  EXPECT_EQ(s.percentile(1.0), 1000'000);
  EXPECT_EQ(s.max_ns, 1000'700);  // exact, not binned
}

TEST(Histogram, SmallSampleUsesCeilingRank) {
  Histogram h(1, 100);
  for (const int v : {5, 1, 3}) h.record(v);
  const auto s = h.snapshot();
  EXPECT_EQ(s.percentile(0.5), 3);   // rank ceil(1.5) = 2 of {1, 3, 5}
  EXPECT_EQ(s.percentile(0.34), 3);  // rank ceil(1.02) = 2
  EXPECT_EQ(s.percentile(0.33), 1);  // rank ceil(0.99) = 1
  EXPECT_EQ(s.percentile(0.99), 5);
}

TEST(Histogram, OverflowReadsAsExactMaximumAndNegativeAsZero) {
  Histogram h(1000, 10);  // bins cover [0, 10 us)
  for (int i = 0; i < 98; ++i) h.record(2500);
  h.record(-40);
  h.record(123'456);
  const auto s = h.snapshot();
  EXPECT_EQ(s.counts.back(), 1u);
  EXPECT_EQ(s.counts[0], 1u);
  EXPECT_EQ(s.percentile(0.5), 2000);
  EXPECT_EQ(s.percentile(1.0), 123'456);
  EXPECT_EQ(summarize(s).max_ns, 123'456);
}

TEST(Histogram, EmptyHistogramReadsZero) {
  Histogram h(1000, 10);
  const auto s = summarize(h.snapshot());
  EXPECT_EQ(s.count, 0u);
  EXPECT_EQ(s.p50_ns, 0);
  EXPECT_EQ(s.max_ns, 0);
}

TEST(Histogram, InvalidShapeNamesTheField) {
  EXPECT_THROW(Histogram(0, 10), std::invalid_argument);
  try {
    Histogram h(1000, 0);
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("histogram.bins"), std::string::npos);
  }
}

TEST(TimingStats, RecordAllocatesNothing) {
  TimingStats stats;
  test::AllocationGuard guard;
  for (int i = 0; i < 10000; ++i) {
    stats.record(i * 10, i);
    stats.record_compute(i);
    stats.record_overrun();
  }
  EXPECT_EQ(guard.allocations(), 0u);
}

TEST(TimingStats, RunFiguresStartAtBeginRunAndTotalsKeepEverything) {
  TimingStats stats;
  for (int i = 0; i < 100; ++i) stats.record(50'000, 2'000);  // 50 us late, 2 us compute
  stats.record_overrun();
  stats.begin_run();
  for (int i = 0; i < 10; ++i) stats.record(4'000 + i * 100, 1'000);
  stats.record_overrun();
  stats.record_overrun();

  const TimingReport r = stats.report();
  EXPECT_EQ(r.total.ticks, 110u);
  EXPECT_EQ(r.total.overruns, 3u);
  EXPECT_EQ(r.total.wake_latency.max_ns, 50'000);
  EXPECT_EQ(r.total.wake_latency.p50_ns, 50'000);

  EXPECT_EQ(r.run.ticks, 10u);
  EXPECT_EQ(r.run.overruns, 2u);
  EXPECT_EQ(r.run.wake_latency.max_ns, 4'900);  // exact run maximum, not the total's
  EXPECT_EQ(r.run.wake_latency.p50_ns, 4'000);
  EXPECT_EQ(r.run.compute.p99_ns, 1'000);
  EXPECT_EQ(r.run.compute.max_ns, 1'000);
}

TEST(TimingStats, BeforeAnyRunTheRunIsEverything) {
  TimingStats stats;
  stats.record(7'000, 300);
  const TimingReport r = stats.report();
  EXPECT_EQ(r.run.ticks, 1u);
  EXPECT_EQ(r.run.wake_latency.max_ns, 7'000);
  EXPECT_EQ(r.run.compute.p50_ns, 300);
}

TEST(TimingStats, FastModeTicksHaveComputeButNoLatency) {
  TimingStats stats;
  for (int i = 0; i < 5; ++i) stats.record_compute(1'234);
  const TimingReport r = stats.report();
  EXPECT_EQ(r.total.ticks, 5u);
  EXPECT_EQ(r.total.wake_latency.count, 0u);
  EXPECT_EQ(r.total.compute.p50_ns, 1'200);
  EXPECT_EQ(r.total.compute.max_ns, 1'234);
}

}  // namespace
}  // namespace jointrig
