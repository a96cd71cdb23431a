#pragma once
// Counts calls to the global operator new (replaced in alloc_counter.cpp) so that tests can prove
// that a real-time call allocates nothing:
//
//   AllocationGuard guard;
//   controller.step(sensors, ref);
//   EXPECT_EQ(guard.allocations(), 0);

#include <atomic>
#include <cstddef>

namespace jointrig::test {

std::size_t allocation_count() noexcept;

class AllocationGuard {
 public:
  AllocationGuard() : start_(allocation_count()) {}
  [[nodiscard]] std::size_t allocations() const { return allocation_count() - start_; }

 private:
  std::size_t start_;
};

}  // namespace jointrig::test
