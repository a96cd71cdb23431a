#include "rt_core/blocks/integrator.hpp"
#include "rt_core/blocks/rrc.hpp"
#include "rt_core/controllers/controllers.hpp"
#include "rt_core/controllers/mnc_stage.hpp"
#include "rt_core/design/design_rrc.hpp"

namespace jointrig {

// Fig. 2.13: conventional load-side torque control based on RRC. The external torque comes from
// the sensors, tau_l^ext_hat = tau_s - J_ln a_l; the outer loop
//   i~_q^ref = K_if / s (tau_l^cmd - tau_l^ext_hat) - K_pf tau_l^ext_hat - K_vf omega_m
// drives the RRC (2.30)-(2.32) on the motor normalised by the MNC (3.1). This is the loop whose
// closed form is (2.33)-(2.34) and whose open loop is (2.52)-(2.57); the gains come from the
// binomial stability-index design (design_rrc.hpp).
BuiltController build_rrc_ltc(const ControllerSpec& spec, const PlantParams& plant) {
  OptionReader options(spec);
  const double ken = options.positive("Ken_Nm_rad", plant.Ke_Nm_rad);
  const double g_dm = options.positive("g_dm_rad_s", 628.0);
  options.finish();
  const RrcLtcDesign g = design_rrc_ltc(plant, ken);

  Diagram d = controller_skeleton();
  d.sum("tau_ext_hat_Nm", {{1.0, "tau_s_Nm"}, {-plant.Jl_kgm2, "a_l_rad_s2"}});
  d.gain("loop_feedback", 1.0, "tau_ext_hat_Nm");
  d.sum("torque_error_Nm", {{1.0, "ref"}, {-1.0, "loop_feedback"}});
  d.block("torque_integral", Integrator::model({g.K_if}), {"torque_error_Nm"}, {"iq_integral_A"});
  // Anti-windup under the current limit (controller.hpp): the integral reaches i_q^ref through
  // the RRC's alpha, and tracks the applied command with T_t = tau_c.
  d.back_calculation("torque_integral", Integrator::back_calculation(g.alpha, g.tau_c_s));
  d.sum("iq_tilde_A",
        {{1.0, "iq_integral_A"}, {-g.K_pf, "tau_ext_hat_Nm"}, {-g.K_vf, "omega_m_rad_s"}});
  d.block("rrc", Rrc::model({g.alpha, plant.Kt_Nm_A, plant.Rg}), {"iq_tilde_A", "tau_s_Nm"},
          {"iq_rrc_A"});
  add_mnc_stage(d, plant, g_dm, "iq_rrc_A");

  Design design{"rrc_ltc",
                "tau_l^cmd [N m]",
                {{"Ken_Nm_rad", ken},
                 {"g_dm_rad_s", g_dm},
                 {"alpha", g.alpha},
                 {"K_vf", g.K_vf},
                 {"K_pf", g.K_pf},
                 {"K_if", g.K_if}},
                {{"tau_c_s", g.tau_c_s},
                 {"H_r", g.H_r},
                 {"omega_r_rrc_rad_s", g.omega_r_rrc_rad_s},
                 {"omega_r1_rad_s", g.omega_r1_rad_s},
                 {"omega_r2_rad_s", g.omega_r2_rad_s},
                 {"omega_r1_rrc_rad_s", g.omega_r1_rrc_rad_s},
                 {"omega_r2_rrc_rad_s", g.omega_r2_rrc_rad_s}}};
  return {std::move(d), std::move(design)};
}

}  // namespace jointrig
