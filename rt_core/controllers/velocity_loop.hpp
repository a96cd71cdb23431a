#pragma once
// Wiring shared by the chapter 4-5 controllers (errc_ltc, force_impulse, force_impulse_ltc,
// velocity_pi): the motor-side PI velocity control with FPIDO (Fig. 4.8) and the first-order
// LVOB (Fig. 4.10), with their options read once.

#include <string>

#include "rt_core/blocks/force_impulse.hpp"
#include "rt_core/blocks/fpido.hpp"
#include "rt_core/blocks/lvob.hpp"
#include "rt_core/blocks/velocity_pi.hpp"
#include "rt_core/controllers/controller.hpp"

namespace jointrig {

struct VelocityLoop {
  Fpido::Params fpido;
  VelocityPi::Params pi;
  double omega_n_rad_s = 0.0;
  double zeta = 0.0;
};

/// Options g_dm_rad_s (628), omega_n_rad_s (1000), zeta (1.0; with it the loop reproduces the
/// gain margins of Table 4.2, see rt_core/LVOB.md); gains by (4.2)-(4.3).
VelocityLoop read_velocity_loop(OptionReader& options, const PlantParams& plant);

/// Adds the PI (omega_m^ref = `omega_ref`, velocity feedback `omega_fb`, with back-calculation
/// anti-windup) and the FPIDO, and defines "iq_pi_A", "tau_dis_hat_Nm" and
/// "iq_ref_A" = iq_pi_A + tau_dis_hat_Nm / K_tn.
void wire_velocity_loop(Diagram& d, const VelocityLoop& loop, const std::string& omega_ref,
                        const std::string& omega_fb);

/// Adds the LVOB from omega_m_rad_s and tau_s_Nm; defines "omega_l_hat_rad_s".
void wire_lvob(Diagram& d, const Lvob::Params& lvob);

/// Appends the gains of the velocity loop (and of the LVOB if given) to a design.
void add_gains(Design& design, const VelocityLoop& loop);
void add_gains(Design& design, const Lvob::Params& lvob, double g_wl_rad_s);

/// The options, gains and design report shared by force_impulse and force_impulse_ltc:
/// Ken_Nm_rad (plant K_e), g_wl_rad_s (628) and the velocity loop's; gains by (5.5)-(5.7).
struct ForceImpulseSetup {
  double Ken_Nm_rad = 0.0;
  double g_wl_rad_s = 0.0;
  ForceImpulse::Params gains;
  Lvob::Params lvob;
  VelocityLoop loop;
  Design design;
};
ForceImpulseSetup read_force_impulse(const ControllerSpec& spec, const PlantParams& plant,
                                     const std::string& reference);

}  // namespace jointrig
