#pragma once
// Counts the heap allocations of the test process (operator new and the C allocation functions
// malloc, calloc, realloc, aligned_alloc, posix_memalign; alloc_counter.cpp says how, with and
// without AddressSanitizer) so that tests can prove that a real-time call allocates nothing:
//
//   AllocationGuard guard;
//   controller.step(sensors, ref);
//   EXPECT_EQ(guard.allocations(), 0);

#include <atomic>
#include <cstddef>

namespace jointrig::test {

std::size_t allocation_count() noexcept;
/// The allocations made by the calling thread (for a thread the test does not control, such as
/// the daemon's loop: a rig on it reads this in every tick).
std::size_t thread_allocation_count() noexcept;

/// Whether the C allocation functions are counted too (false only if ASan refused the hook).
bool counts_malloc() noexcept;

class AllocationGuard {
 public:
  AllocationGuard() : start_(allocation_count()) {}
  [[nodiscard]] std::size_t allocations() const { return allocation_count() - start_; }

 private:
  std::size_t start_;
};

}  // namespace jointrig::test
