// Every registered controller: step() allocates nothing, with its default design.

#include <gtest/gtest.h>

#include <cmath>

#include "rigs/profile.hpp"
#include "rt_core/controller.hpp"
#include "tests/support/alloc_counter.hpp"

namespace jointrig {
namespace {

TEST(Controllers, StepNeverAllocates) {
  const RigProfile profile = load_profile("default");
  const std::vector<std::string> types = controller_types();
  ASSERT_GE(types.size(), 6u);
  for (const auto& type : types) {
    Controller c = make_controller({type, {}, {}}, profile.plant, profile.period_s);
    Sensors s;
    double sum = 0.0;
    test::AllocationGuard guard;
    for (int k = 0; k < 200; ++k) {
      s.omega_m_rad_s = 0.01 * std::sin(0.01 * k);
      s.tau_s_Nm = 0.1 * std::cos(0.01 * k);
      s.a_l_rad_s2 = 0.001 * k;
      sum += c.step(s, 1.0);
    }
    EXPECT_EQ(guard.allocations(), 0u) << type;
    EXPECT_TRUE(std::isfinite(sum)) << type;
  }
}

}  // namespace
}  // namespace jointrig
