#include "rt_core/blocks/dob.hpp"

#include "rt_core/controllers/controllers.hpp"

namespace jointrig {

// Fig. 2.6: acceleration control of the motor side by a DOB. The estimated disturbance (2.3),
// which includes tau_s / R_g, is fed forward:
//   i_q^ref = (J_mn a_m^ref + tau_m^dis_hat) / K_tn.
BuiltController build_dob(const ControllerSpec& spec, const PlantParams& plant) {
  OptionReader options(spec);
  const Dob::Params dob{options.positive("g_dm_rad_s", 628.0), plant.Kt_Nm_A, plant.Jm_kgm2};
  options.finish();

  Diagram d = controller_skeleton();
  d.block("dob", Dob::model(dob), {"iq_ref_A", "omega_m_rad_s"}, {"tau_dis_hat_Nm"});
  d.sum("iq_ref_A",
        {{plant.Jm_kgm2 / plant.Kt_Nm_A, "ref"}, {1.0 / plant.Kt_Nm_A, "tau_dis_hat_Nm"}});
  Design design{"dob", "a_m^ref [rad/s^2]", {{"g_dm_rad_s", dob.g_dm_rad_s}}, {}};
  return {std::move(d), std::move(design)};
}

}  // namespace jointrig
