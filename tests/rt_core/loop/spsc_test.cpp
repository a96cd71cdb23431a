#include "rt_core/loop/spsc.hpp"

#include <gtest/gtest.h>

#include <atomic>
#include <thread>

#include "tests/support/alloc_counter.hpp"

namespace jointrig {
namespace {

TEST(SpscQueue, FullQueueDropsAndCountsWithoutBlocking) {
  SpscQueue<int, 4> q;
  for (int i = 0; i < 4; ++i) EXPECT_TRUE(q.push(i));
  EXPECT_FALSE(q.push(100));
  EXPECT_FALSE(q.push(101));
  EXPECT_EQ(q.dropped(), 2u);
  EXPECT_EQ(q.read_available(), 4u);
  int v = -1;
  for (int i = 0; i < 4; ++i) {
    ASSERT_TRUE(q.pop(v));
    EXPECT_EQ(v, i);  // the dropped elements never appear
  }
  EXPECT_FALSE(q.pop(v));
  EXPECT_TRUE(q.push(5));  // room again after popping
  EXPECT_EQ(q.dropped(), 2u);
}

TEST(SpscQueue, PushAndPopAllocateNothing) {
  SpscQueue<double, 16> q;
  test::AllocationGuard guard;
  for (int i = 0; i < 100; ++i) q.push(i * 0.5);
  double out[16];
  const std::size_t n = q.pop(out, 16);
  EXPECT_EQ(guard.allocations(), 0u);
  EXPECT_EQ(n, 16u);
  EXPECT_EQ(q.dropped(), 84u);
  EXPECT_EQ(out[15], 7.5);
}

// One producer, one consumer: everything pushed successfully arrives once and in order, and
// pushed + dropped accounts for every attempt.
TEST(SpscQueue, ConcurrentProducerAndConsumerLoseNothingUncounted) {
  constexpr int kAttempts = 200000;
  SpscQueue<int, 64> q;
  int accepted = 0;
  std::atomic<bool> done{false};
  std::thread producer([&] {
    for (int i = 0; i < kAttempts; ++i) accepted += q.push(i) ? 1 : 0;
    done.store(true, std::memory_order_release);
  });
  int received = 0;
  int last = -1;
  bool ordered = true;
  for (;;) {
    const bool finished = done.load(std::memory_order_acquire);
    int v = 0;
    while (q.pop(v)) {
      ordered = ordered && v > last;
      last = v;
      ++received;
    }
    if (finished) break;
  }
  producer.join();
  EXPECT_TRUE(ordered);
  EXPECT_EQ(received, accepted);
  EXPECT_EQ(static_cast<std::uint64_t>(received) + q.dropped(),
            static_cast<std::uint64_t>(kAttempts));
}

}  // namespace
}  // namespace jointrig
