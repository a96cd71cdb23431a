#pragma once
// Integrator y = (k / s) u. Used for the force impulses P_s = tau_s / s and P_e = tau_l^ext / s
// (Section 5.3.1) and for the ramp command P^cmd = tau^cmd / s of Fig. 5.5.

#include "rt_core/linear/lti.hpp"
#include "rt_core/linear/state_space.hpp"

namespace jointrig {

class Integrator {
 public:
  struct Params {
    double gain = 1.0;  ///< k [1/s times the output unit per input unit]
    void validate() const;
  };

  /// x' = k u, y = x. Input u, output y.
  static StateSpace model(const Params& p);
  /// Back-calculation anti-windup for an integrator whose output y enters the controller's
  /// command with the gain `command_gain` (Diagram::back_calculation; see
  /// rt_core/controllers/controller.hpp): while the command is limited by e = i_applied -
  /// i_commanded,
  ///   x' = k u + e / (command_gain T_t),
  /// so that its share of the command tracks the applied one with the time constant
  /// `tracking_time_s` (rrc_ltc: the torque integral, command_gain = alpha, T_t = tau_c of the
  /// binomial design). Linear in e, so it joins the controller's one precomputed saturation
  /// column.
  static Eigen::VectorXd back_calculation(double command_gain, double tracking_time_s);

  Integrator(const Params& p, double period_s);
  /// Returns y at this sample (the integral of all earlier inputs), then integrates u.
  double step(double u) noexcept;
  void reset() noexcept { lti_.reset(); }

 private:
  DiscreteLti lti_;
};

}  // namespace jointrig
