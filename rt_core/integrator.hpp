#pragma once
// Integrator y = (k / s) u. Used for the force impulses P_s = tau_s / s and P_e = tau_l^ext / s
// (Section 5.3.1) and for the ramp command P^cmd = tau^cmd / s of Fig. 5.5.

#include "rt_core/lti.hpp"
#include "rt_core/state_space.hpp"

namespace jointrig {

class Integrator {
 public:
  struct Params {
    double gain = 1.0;  ///< k [1/s times the output unit per input unit]
    void validate() const;
  };

  /// x' = k u, y = x. Input u, output y.
  static StateSpace model(const Params& p);

  Integrator(const Params& p, double period_s);
  /// Returns y at this sample (the integral of all earlier inputs), then integrates u.
  double step(double u) noexcept;
  void reset() noexcept { lti_.reset(); }

 private:
  DiscreteLti lti_;
};

}  // namespace jointrig
