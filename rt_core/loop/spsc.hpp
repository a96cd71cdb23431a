#pragma once
// Bounded single-producer/single-consumer queues across the real-time boundary: plans and
// commands into the tick, telemetry out of it. A thin wrapper over boost::lockfree::spsc_queue
// with a compile-time capacity (its storage is inside the object, so construction allocates
// nothing after the owner is built) and a push that never blocks: when the queue is full the
// element is dropped and counted, because the tick must never wait for a consumer.
//
// Exactly one thread may push and exactly one thread may pop. dropped() may be read from any
// thread.

#include <atomic>
#include <boost/lockfree/spsc_queue.hpp>
#include <cstddef>
#include <cstdint>
#include <type_traits>

namespace jointrig {

template <class T, std::size_t Capacity>
class SpscQueue {
  static_assert(Capacity > 0, "SpscQueue needs a positive capacity");
  static_assert(std::is_nothrow_copy_assignable_v<T>,
                "SpscQueue elements must copy without throwing");

 public:
  static constexpr std::size_t capacity = Capacity;

  /// Producer side. Returns false, and counts the drop, when the queue is full.
  bool push(const T& value) noexcept {
    if (queue_.push(value)) return true;
    dropped_.fetch_add(1, std::memory_order_relaxed);
    return false;
  }

  /// Consumer side. Returns false when the queue is empty.
  bool pop(T& out) noexcept { return queue_.pop(out); }

  /// Consumer side: pops up to `n` elements into `out`; returns how many.
  std::size_t pop(T* out, std::size_t n) noexcept { return queue_.pop(out, n); }

  /// Consumer side: elements ready to pop.
  [[nodiscard]] std::size_t read_available() const noexcept { return queue_.read_available(); }

  /// Producer side: free slots (push() succeeds while this is positive).
  [[nodiscard]] std::size_t write_available() const noexcept { return queue_.write_available(); }
  /// Elements dropped by push() because the queue was full, since construction.
  [[nodiscard]] std::uint64_t dropped() const noexcept {
    return dropped_.load(std::memory_order_relaxed);
  }

 private:
  boost::lockfree::spsc_queue<T, boost::lockfree::capacity<Capacity>> queue_;
  std::atomic<std::uint64_t> dropped_{0};
};

}  // namespace jointrig
