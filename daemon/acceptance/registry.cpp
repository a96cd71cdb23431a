// The battery's tests, in order (issue 14's list). Each test lives in its own file in
// daemon/acceptance/tests/ and is added here.
#include <array>

#include "daemon/acceptance/acceptance_test.hpp"
#include "daemon/acceptance/tests/tests.hpp"

namespace jointrig::acceptance {

std::span<const AcceptanceTest* const> all_tests() {
  static const std::array<const AcceptanceTest*, 10> tests{
      &self_check_test(),   &kt_test(),           &breakaway_test(),   &friction_test(),
      &torque_twist_test(), &frf_test(),          &drivability_test(), &ttc_step_test(),
      &contact_test(),      &ke_robustness_test()};
  return tests;
}

const AcceptanceTest* find_test(std::string_view name) {
  for (const AcceptanceTest* t : all_tests()) {
    if (t->name() == name) {
      return t;
    }
  }
  return nullptr;
}

}  // namespace jointrig::acceptance
