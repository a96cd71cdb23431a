// The battery's tests, in order (issue 14's list). Each test lives in its own file in
// daemon/acceptance/tests/ and is added here.
#include <array>

#include "daemon/acceptance/acceptance_test.hpp"

namespace jointrig::acceptance {

std::span<const AcceptanceTest* const> all_tests() {
  static const std::array<const AcceptanceTest*, 0> tests{};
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
