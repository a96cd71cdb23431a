#include "rt_core/blocks/integrator.hpp"
#include "rt_core/controllers/controllers.hpp"
#include "rt_core/controllers/velocity_loop.hpp"

namespace jointrig {

// Fig. 5.5: load-side torque control through force impulse control (Fig. 5.3), with the ramp
// command P^cmd = tau^cmd / s. ref = tau^cmd [N m]. Here the fed-back quantity is tau_s, which
// "loop_feedback" carries into the P_s integrator (P^cmd - P_s = (tau^cmd - tau_s) / s), so that
// the loop cut there has the same open loop as errc_ltc's with K_i -> K_p, K_p -> K_v.
BuiltController build_force_impulse_ltc(const ControllerSpec& spec, const PlantParams& plant) {
  ForceImpulseSetup s = read_force_impulse(spec, plant, "tau^cmd [N m]");

  Diagram d = controller_skeleton();
  d.block("P_cmd", Integrator::model({1.0}), {"ref"}, {"P_cmd_Nms"});
  d.gain("loop_feedback", 1.0, "tau_s_Nm");
  d.block("P_s", Integrator::model({1.0}), {"loop_feedback"}, {"P_s_Nms"});
  wire_lvob(d, s.lvob);
  d.block("force_impulse", ForceImpulse::model(s.gains),
          {"P_cmd_Nms", "P_s_Nms", "tau_s_Nm", "omega_l_hat_rad_s"}, {"omega_m_ref_rad_s"});
  wire_velocity_loop(d, s.loop, "omega_m_ref_rad_s", "omega_m_rad_s");
  return {std::move(d), std::move(s.design)};
}

}  // namespace jointrig
