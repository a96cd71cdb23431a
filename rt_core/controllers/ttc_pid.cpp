#include "rt_core/blocks/ttc_pid.hpp"

#include <cmath>

#include "rt_core/controllers/controllers.hpp"
#include "rt_core/controllers/mnc_stage.hpp"
#include "rt_core/design/design_ttc.hpp"

namespace jointrig {

// Fig. A.2: PID-type TTC with a pseudo differentiator (ttc_pid.hpp), gains from (A.5)-(A.9), on
// the motor normalised by the MNC (Appendix A.2 assumes friction compensated). Closed form (A.2).
// Under the current limit the integral tracks the applied command (back-calculation,
// T_t = 1 / g_ts) and the MNC sees the applied current (controller.hpp).
BuiltController build_ttc_pid(const ControllerSpec& spec, const PlantParams& plant) {
  OptionReader options(spec);
  const double g_dm = options.positive("g_dm_rad_s", 628.0);
  const std::vector<double> poles = options.poles({350.0, 350.0, 350.0, 350.0});
  options.finish();
  const TtcPidDesign g = design_ttc_pid(plant, poles);  // A.2: all poles at 350 rad/s

  Diagram d = controller_skeleton();
  d.gain("loop_feedback", 1.0, "tau_s_Nm");
  d.sum("torque_error_Nm", {{1.0, "ref"}, {-1.0, "loop_feedback"}});
  const TtcPid::Params ttc{g.K_p, g.K_i, g.K_d, g.g_pd_rad_s};
  d.block("ttc", TtcPid::model(ttc), {"torque_error_Nm"}, {"iq_ttc_A"});
  d.back_calculation("ttc", TtcPid::back_calculation(ttc, 1.0 / std::pow(g.g_t0, 0.25)));
  add_mnc_stage(d, plant, g_dm, "iq_ttc_A");

  Design design{"ttc_pid",
                "tau_s^ref [N m]",
                {{"K_p", g.K_p},
                 {"K_i", g.K_i},
                 {"K_d", g.K_d},
                 {"g_pd_rad_s", g.g_pd_rad_s},
                 {"g_dm_rad_s", g_dm}},
                {{"g_ts_rad_s", std::pow(g.g_t0, 0.25)}}};
  return {std::move(d), std::move(design)};
}

}  // namespace jointrig
