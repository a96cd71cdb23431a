#include "rt_core/controllers/velocity_loop.hpp"

#include "rt_core/design/design_errc.hpp"

namespace jointrig {

VelocityLoop read_velocity_loop(OptionReader& options, const PlantParams& plant) {
  VelocityLoop loop;
  loop.fpido = {options.positive("g_dm_rad_s", 628.0), plant.Kt_Nm_A, plant.Jm_kgm2, plant.Rg, 0.0};
  loop.omega_n_rad_s = options.positive("omega_n_rad_s", 1000.0);
  loop.zeta = options.positive("zeta", 1.0);
  loop.pi = design_velocity_pi(plant, loop.omega_n_rad_s, loop.zeta);
  return loop;
}

void wire_velocity_loop(Diagram& d, const VelocityLoop& loop, const std::string& omega_ref,
                        const std::string& omega_fb) {
  d.block("velocity_pi", VelocityPi::model(loop.pi), {omega_ref, omega_fb}, {"iq_pi_A"});
  d.back_calculation("velocity_pi", VelocityPi::back_calculation(loop.pi));
  d.block("fpido", Fpido::model(loop.fpido), {"iq_ref_A", "omega_m_rad_s", "tau_s_Nm"},
          {"tau_dis_hat_Nm"});
  d.sum("iq_ref_A", {{1.0, "iq_pi_A"}, {1.0 / loop.fpido.Kt_Nm_A, "tau_dis_hat_Nm"}});
}

void wire_lvob(Diagram& d, const Lvob::Params& lvob) {
  d.block("lvob", Lvob::model(lvob), {"omega_m_rad_s", "tau_s_Nm"}, {"omega_l_hat_rad_s"});
}

void add_gains(Design& design, const VelocityLoop& loop) {
  design.gains.insert(design.gains.end(), {{"g_dm_rad_s", loop.fpido.g_dm_rad_s},
                                           {"omega_n_rad_s", loop.omega_n_rad_s},
                                           {"zeta", loop.zeta},
                                           {"Kps_A_s_rad", loop.pi.Kps_A_s_rad},
                                           {"Kis_A_rad", loop.pi.Kis_A_rad}});
}

void add_gains(Design& design, const Lvob::Params& lvob, double g_wl_rad_s) {
  design.gains.insert(
      design.gains.end(),
      {{"g_wl_rad_s", g_wl_rad_s}, {"k1_rad_s", lvob.k1_rad_s}, {"k2", lvob.k2}, {"k3", lvob.k3}});
}

ForceImpulseSetup read_force_impulse(const ControllerSpec& spec, const PlantParams& plant,
                                     const std::string& reference) {
  OptionReader options(spec);
  ForceImpulseSetup s;
  s.Ken_Nm_rad = options.positive("Ken_Nm_rad", plant.Ke_Nm_rad);
  s.g_wl_rad_s = options.positive("g_wl_rad_s", 628.0);
  s.loop = read_velocity_loop(options, plant);
  options.finish();
  s.gains = design_force_impulse(plant, s.Ken_Nm_rad);
  s.lvob = design_lvob(plant, s.g_wl_rad_s);

  s.design = {spec.type, reference, {}, {}};
  s.design.gains = {
      {"Ken_Nm_rad", s.Ken_Nm_rad}, {"beta", s.gains.beta}, {"Kv", s.gains.Kv}, {"Kp", s.gains.Kp}};
  add_gains(s.design, s.lvob, s.g_wl_rad_s);
  add_gains(s.design, s.loop);
  // The force impulse design is the ERRC's binomial design renamed (K_p -> K_v, K_i -> K_p).
  const ErrcFrequencies f =
      errc_frequencies(plant, s.Ken_Nm_rad, {s.gains.beta, s.gains.Kv, s.gains.Kp, plant.Rg});
  s.design.frequencies = {{"omega_ae_rad_s", f.omega_ae_rad_s},
                          {"omega_re_rad_s", f.omega_re_plant_rad_s},
                          {"omega_re_errc_rad_s", f.omega_re_errc_rad_s},
                          {"H_r", f.H_r}};
  return s;
}

}  // namespace jointrig
