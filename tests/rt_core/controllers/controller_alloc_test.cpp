// Every registered controller: step() allocates nothing, with its default design.

#include <gtest/gtest.h>

#include <cmath>

#include "rigs/profile/profile.hpp"
#include "rt_core/controllers/controller.hpp"
#include "tests/support/controller_probe.hpp"

namespace jointrig {
namespace {

TEST(Controllers, StepNeverAllocates) {
  const RigProfile profile = load_profile("default");
  const std::vector<std::string> types = controller_types();
  ASSERT_GE(types.size(), 6u);
  for (const auto& type : types) {
    Controller c = make_controller({type, {}, {}}, profile.plant, profile.period_s);
    const test::StepProbe probe = test::probe_steps(c);
    EXPECT_EQ(probe.allocations, 0u) << type;
    EXPECT_TRUE(std::isfinite(probe.sum)) << type;
  }
}

}  // namespace
}  // namespace jointrig
