#pragma once
// Steps a controller with slowly varying sensors under an AllocationGuard: the shared body of
// the "step() allocates nothing" tests.

#include <cstddef>

#include "rt_core/controllers/controller.hpp"

namespace jointrig::test {

struct StepProbe {
  std::size_t allocations = 0;  ///< operator new calls during the steps
  double sum = 0.0;             ///< sum of the current references (finite if the loop is sane)
};

StepProbe probe_steps(Controller& controller, int steps = 200);

}  // namespace jointrig::test
