#include "tests/support/controller_probe.hpp"

#include <cmath>

#include "tests/support/alloc_counter.hpp"

namespace jointrig::test {

StepProbe probe_steps(Controller& c, int steps) {
  Sensors s;
  StepProbe out;
  AllocationGuard guard;
  for (int k = 0; k < steps; ++k) {
    s.omega_m_rad_s = 0.01 * std::sin(0.01 * k);
    s.tau_s_Nm = 0.1 * std::cos(0.01 * k);
    s.a_l_rad_s2 = 0.001 * k;
    out.sum += c.step(s, 1.0);
  }
  out.allocations = guard.allocations();
  return out;
}

}  // namespace jointrig::test
