#pragma once
// The last stage of the controllers that run on the plant normalised by the MNC (Figs. 2.13, 3.4,
// A.2): i_q^ref = i_q' + tau_dm_hat / K_tn, the MNC (3.1) fed with the controller's own i_q^ref.

#include <string>

#include "rt_core/blocks/mnc.hpp"
#include "rt_core/core/plant_params.hpp"
#include "rt_core/linear/diagram.hpp"

namespace jointrig {

/// Defines "tau_dm_hat_Nm" and "iq_ref_A" = `iq_in` + tau_dm_hat / K_tn in `d`.
inline void add_mnc_stage(Diagram& d, const PlantParams& plant, double g_dm_rad_s,
                          const std::string& iq_in) {
  const Mnc::Params mnc{g_dm_rad_s, plant.Kt_Nm_A, plant.Jm_kgm2, plant.Rg};
  d.block("mnc", Mnc::model(mnc), {"iq_ref_A", "omega_m_rad_s", "tau_s_Nm"}, {"tau_dm_hat_Nm"});
  d.sum("iq_ref_A", {{1.0, iq_in}, {1.0 / plant.Kt_Nm_A, "tau_dm_hat_Nm"}});
}

}  // namespace jointrig
