#include "rt_core/blocks/ltob.hpp"
#include "rt_core/controllers/controllers.hpp"

namespace jointrig {

// Fig. 2.8: back-forward drivable control based on load-side torque control. The LTOB (2.19)-
// (2.25) estimates tau_l^ext; the load-side torque controller C_t = 1/J_ln asks the load for
// a_l^ref = C_t (tau_l^cmd - tau_l^ext_hat), i.e. the motor for a_m^ref = R_g a_l^ref, and the
// DOB acceleration control of Fig. 2.6 (build_dob, reused whole) realises it. With tau_l^cmd = 0
// this is (2.26); tests/rt_core/ltc_dob_test.cpp holds the diagram to it.
BuiltController build_ltc_dob(const ControllerSpec& spec, const PlantParams& plant) {
  OptionReader options(spec);
  const double g_dm = options.positive("g_dm_rad_s", 628.0);
  const Ltob::Params ltob{options.positive("g_dl_rad_s", 350.0), plant.Ks_Nm_rad, plant.Jl_kgm2,
                          plant.Rg};
  options.finish();
  const double c_t = 1.0 / plant.Jl_kgm2;  // Table 3.2: C_t = 1/J_ln

  Diagram d = controller_skeleton();
  d.block("ltob", Ltob::model(ltob), {"omega_m_rad_s", "tau_s_Nm"}, {"tau_ext_hat_Nm"});
  d.sum("a_m_ref_rad_s2", {{plant.Rg * c_t, "ref"}, {-plant.Rg * c_t, "tau_ext_hat_Nm"}});
  const BuiltController acc = build_dob({"dob", {{"g_dm_rad_s", g_dm}}, {}}, plant);
  std::map<std::string, std::string> bind;
  for (const auto name : kControllerInputs) bind[std::string(name)] = std::string(name);
  bind["ref"] = "a_m_ref_rad_s2";
  d.include(acc.diagram, "acc.", bind);
  d.gain("iq_ref_A", 1.0, "acc.iq_ref_A");

  Design design{"ltc_dob",
                "tau_l^cmd [N m]",
                {{"g_dm_rad_s", g_dm}, {"g_dl_rad_s", ltob.g_dl_rad_s}, {"C_t_per_kgm2", c_t}},
                {}};
  return {std::move(d), std::move(design)};
}

}  // namespace jointrig
