#include "rt_core/controllers/controllers.hpp"
#include "rt_core/controllers/velocity_loop.hpp"

namespace jointrig {

// Fig. 4.8: motor-side PI velocity control with the FPIDO, the velocity loop inside the
// chapter 4-5 controllers. ref = omega_m^ref [rad/s]. The PI's error reads omega_m through
// "loop_feedback"; cut there, G_cl = G_op / (1 + G_op) is G_omega_m of (4.1).
BuiltController build_velocity_pi(const ControllerSpec& spec, const PlantParams& plant) {
  OptionReader options(spec);
  const VelocityLoop loop = read_velocity_loop(options, plant);
  options.finish();

  Diagram d = controller_skeleton();
  d.gain("loop_feedback", 1.0, "omega_m_rad_s");
  wire_velocity_loop(d, loop, "ref", "loop_feedback");
  Design design{"velocity_pi", "omega_m^ref [rad/s]", {}, {}};
  add_gains(design, loop);
  return {std::move(d), std::move(design)};
}

}  // namespace jointrig
