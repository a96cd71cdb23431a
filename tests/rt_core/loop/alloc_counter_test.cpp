// The allocation guard that the "step() never allocates" tests rely on can fail: each way of
// allocating, done on purpose inside a guard, is counted (tests/support/alloc_counter.cpp).

#include "tests/support/alloc_counter.hpp"

#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <cstdlib>
#include <memory>
#include <new>
#include <vector>

namespace jointrig::test {
namespace {

// Volatile sinks, so that the compiler cannot elide an allocation whose result is unused.
void* volatile g_sink = nullptr;

TEST(AllocationGuard, CountsOperatorNew) {
  AllocationGuard guard;
  auto* p = new double(1.0);
  g_sink = p;
  delete p;
  EXPECT_EQ(guard.allocations(), 1u);
  AllocationGuard aligned;
  struct alignas(64) Wide {
    double x[8];
  };
  auto* w = new Wide{};
  g_sink = w;
  delete w;
  EXPECT_EQ(aligned.allocations(), 1u);
}

TEST(AllocationGuard, CountsTheCAllocationFunctions) {
  ASSERT_TRUE(counts_malloc());
  {
    AllocationGuard guard;
    g_sink = std::malloc(24);
    EXPECT_EQ(guard.allocations(), 1u);
    std::free(g_sink);
  }
  {
    AllocationGuard guard;
    g_sink = std::calloc(3, 8);
    EXPECT_EQ(guard.allocations(), 1u);
    std::free(g_sink);
  }
  {
    void* p = std::malloc(8);
    AllocationGuard guard;
    g_sink = std::realloc(p, 4096);
    EXPECT_GE(guard.allocations(), 1u);
    std::free(g_sink);
  }
  {
    AllocationGuard guard;
    g_sink = std::aligned_alloc(64, 128);
    EXPECT_EQ(guard.allocations(), 1u);
    std::free(g_sink);
  }
  {
    AllocationGuard guard;
    void* p = nullptr;
    ASSERT_EQ(posix_memalign(&p, 64, 128), 0);
    g_sink = p;
    EXPECT_EQ(guard.allocations(), 1u);
    std::free(p);
  }
}

// What the real-time code could do by mistake: a std::vector growing, an Eigen dynamic matrix
// (Eigen's own aligned_malloc, which calls std::malloc, not operator new).
TEST(AllocationGuard, CountsContainerAndEigenStorage) {
  {
    AllocationGuard guard;
    std::vector<double> v(100, 1.0);
    g_sink = v.data();
    EXPECT_GE(guard.allocations(), 1u);
  }
  {
    AllocationGuard guard;
    Eigen::MatrixXd m = Eigen::MatrixXd::Identity(7, 7);
    g_sink = m.data();
    EXPECT_GE(guard.allocations(), 1u);
  }
  {
    Eigen::Matrix<double, 4, 4> fixed = Eigen::Matrix<double, 4, 4>::Identity();
    AllocationGuard guard;  // fixed-size Eigen is on the stack: nothing
    fixed = fixed * fixed;
    g_sink = fixed.data();
    EXPECT_EQ(guard.allocations(), 0u);
  }
}

}  // namespace
}  // namespace jointrig::test
