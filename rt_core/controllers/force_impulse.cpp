#include "rt_core/blocks/integrator.hpp"
#include "rt_core/controllers/controllers.hpp"
#include "rt_core/controllers/velocity_loop.hpp"

namespace jointrig {

// Fig. 5.3: force impulse control on the ERRC. The torsion force impulse P_s = tau_s / s is
// integrated from the torque sensor; FPIDO + PI velocity control + first-order LVOB as in
// errc_ltc. ref = P^cmd [N m s]. The impulse error reads P_s through "loop_feedback": cut there,
// G_cl = G_op / (1 + G_op) is P_s / P^cmd of (5.1).
BuiltController build_force_impulse(const ControllerSpec& spec, const PlantParams& plant) {
  ForceImpulseSetup s = read_force_impulse(spec, plant, "P^cmd [N m s]");

  Diagram d = controller_skeleton();
  d.block("P_s", Integrator::model({1.0}), {"tau_s_Nm"}, {"P_s_Nms"});
  d.gain("loop_feedback", 1.0, "P_s_Nms");
  wire_lvob(d, s.lvob);
  d.block("force_impulse", ForceImpulse::model(s.gains),
          {"ref", "loop_feedback", "tau_s_Nm", "omega_l_hat_rad_s"}, {"omega_m_ref_rad_s"});
  wire_velocity_loop(d, s.loop, "omega_m_ref_rad_s", "omega_m_rad_s");
  return {std::move(d), std::move(s.design)};
}

}  // namespace jointrig
