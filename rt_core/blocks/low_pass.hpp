#pragma once
// First-order low-pass filter y = g / (s + g) u: the sensor models L_trq(s) = g_trq / (s + g_trq)
// of Appendix A.1 and B.4 (torsion torque sensor, load accelerometer), and a building block of
// the observers.

#include "rt_core/linear/lti.hpp"
#include "rt_core/linear/state_space.hpp"

namespace jointrig {

class LowPass {
 public:
  struct Params {
    double bandwidth_rad_s = 0.0;  ///< g, the corner frequency [rad/s]
    void validate() const;
  };

  /// x' = -g x + g u, y = x.
  static StateSpace model(const Params& p);

  LowPass(const Params& p, double period_s);
  double step(double u) noexcept;
  void reset() noexcept { lti_.reset(); }

 private:
  DiscreteLti lti_;
};

}  // namespace jointrig
