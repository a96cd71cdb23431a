#include <cmath>

#include "rt_core/blocks/ttc_ip.hpp"
#include "rt_core/blocks/vdo.hpp"
#include "rt_core/controllers/controllers.hpp"
#include "rt_core/controllers/mnc_stage.hpp"
#include "rt_core/design/design_ttc.hpp"

namespace jointrig {

// Fig. 3.4: back-forward drivable control based on TTC using MNC. The VDO (3.4)-(3.11) estimates
// omega_s; the I-P TTC (ttc_ip.hpp) with gains from (3.18)-(3.21) computes i_q', and the MNC (3.1)
// normalises the motor. Closed forms: (3.12) (command), (3.13) with (A.4) (external torque).
// Under the current limit the I-P integral tracks the applied command (back-calculation,
// T_t = 1 / g_ts) and the MNC sees the applied current (controller.hpp).
BuiltController build_ttc_mnc(const ControllerSpec& spec, const PlantParams& plant) {
  OptionReader options(spec);
  const Vdo::Params vdo{options.positive("g_dl_rad_s", 350.0), plant.Ks_Nm_rad, plant.Jl_kgm2,
                        plant.Rg};
  const double g_dm = options.positive("g_dm_rad_s", 628.0);
  const std::vector<double> poles = options.poles({350.0, 350.0, 350.0});
  options.finish();
  const TtcIpDesign g = design_ttc_ip(plant, poles);  // Table 3.2: g_ts = 350 rad/s

  Diagram d = controller_skeleton();
  d.block("vdo", Vdo::model(vdo), {"omega_m_rad_s", "tau_s_Nm"}, {"omega_s_hat_rad_s"});
  d.gain("loop_feedback", 1.0, "tau_s_Nm");
  d.sum("torque_error_Nm", {{1.0, "ref"}, {-1.0, "loop_feedback"}});
  const TtcIp::Params ttc{g.K_i1, g.K_pt, g.f_s};
  d.block("ttc", TtcIp::model(ttc), {"torque_error_Nm", "tau_s_Nm", "omega_s_hat_rad_s"},
          {"iq_ttc_A"});
  d.back_calculation("ttc", TtcIp::back_calculation(ttc, 1.0 / std::cbrt(g.g_t0)));
  add_mnc_stage(d, plant, g_dm, "iq_ttc_A");

  Design design{"ttc_mnc",
                "tau_s^ref [N m]",
                {{"K_i1", g.K_i1},
                 {"K_pt", g.K_pt},
                 {"f_s", g.f_s},
                 {"g_dl_rad_s", vdo.g_dl_rad_s},
                 {"g_dm_rad_s", g_dm}},
                {{"g_ts_rad_s", std::cbrt(g.g_t0)}}};
  return {std::move(d), std::move(design)};
}

}  // namespace jointrig
