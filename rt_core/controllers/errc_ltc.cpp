#include "rt_core/blocks/errc.hpp"
#include "rt_core/controllers/controllers.hpp"
#include "rt_core/controllers/velocity_loop.hpp"
#include "rt_core/design/design_errc.hpp"

namespace jointrig {

// Fig. 4.12: load-side torque control by back-forward drivable torsion torque control on the
// ERRC. FPIDO + motor-side PI velocity control (Fig. 4.8) + first-order LVOB (Fig. 4.10) + I-P
// torque controller with the resonance ratio gain beta (Figs. 4.13-4.14). ref = tau_l^cmd [N m].
// The integral path reads tau_s through "loop_feedback": cut there, the loop is the 10th-order
// open loop (4.25) (whose denominator has no s^0 term), closed G_cl = G_op / (1 + G_op).
BuiltController build_errc_ltc(const ControllerSpec& spec, const PlantParams& plant) {
  OptionReader options(spec);
  const double ken = options.positive("Ken_Nm_rad", plant.Ke_Nm_rad);
  const double g_wl = options.positive("g_wl_rad_s", 628.0);
  const VelocityLoop loop = read_velocity_loop(options, plant);
  StabilityIndices gamma;
  gamma.gamma1 = options.positive("gamma1", gamma.gamma1);
  gamma.gamma2 = options.positive("gamma2", gamma.gamma2);
  gamma.gamma3 = options.positive("gamma3", gamma.gamma3);
  options.finish();
  const Errc::Params errc = design_errc(plant, ken, gamma);
  const Lvob::Params lvob = design_lvob(plant, g_wl);

  Diagram d = controller_skeleton();
  d.gain("loop_feedback", 1.0, "tau_s_Nm");
  wire_lvob(d, lvob);
  d.block("errc", Errc::model(errc), {"ref", "loop_feedback", "tau_s_Nm", "omega_l_hat_rad_s"},
          {"omega_m_ref_rad_s"});
  wire_velocity_loop(d, loop, "omega_m_ref_rad_s", "omega_m_rad_s");

  Design design{"errc_ltc", "tau_l^cmd [N m]", {}, {}};
  design.gains = {{"Ken_Nm_rad", ken},      {"gamma1", gamma.gamma1}, {"gamma2", gamma.gamma2},
                  {"gamma3", gamma.gamma3}, {"beta", errc.beta},      {"Kp", errc.Kp},
                  {"Ki", errc.Ki}};
  add_gains(design, lvob, g_wl);
  add_gains(design, loop);
  const ErrcFrequencies f = errc_frequencies(plant, ken, errc);
  design.frequencies = {{"omega_ae_rad_s", f.omega_ae_rad_s},
                        {"omega_re_rad_s", f.omega_re_plant_rad_s},
                        {"omega_re_errc_rad_s", f.omega_re_errc_rad_s},
                        {"H_r", f.H_r},
                        {"tau_c_s", f.tau_c_s}};
  return {std::move(d), std::move(design)};
}

}  // namespace jointrig
