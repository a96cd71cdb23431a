#include "rt_core/design/design_errc.hpp"

#include <cmath>
#include <stdexcept>

#include "rt_core/core/check.hpp"

namespace jointrig {

void StabilityIndices::validate() const {
  require_positive("errc.gamma1", gamma1);
  require_positive("errc.gamma2", gamma2);
  require_positive("errc.gamma3", gamma3);
  if (!(gamma1 * gamma2 * gamma3 > gamma1 + gamma3)) {
    throw FieldError(
        "errc.gamma2",
        "errc.gamma2: gamma1 gamma2 gamma3 must exceed gamma1 + gamma3 (else beta <= 0)");
  }
}

Errc::Params design_errc(const PlantParams& nominal, double Ken_Nm_rad, const StabilityIndices& g) {
  nominal.validate();
  require_positive("errc.Ken_Nm_rad", Ken_Nm_rad);
  g.validate();
  const double ks = nominal.Ks_Nm_rad;
  const double w_ae = std::sqrt(Ken_Nm_rad / nominal.Jl_kgm2);
  Errc::Params p;
  p.Rg = nominal.Rg;
  p.beta = Ken_Nm_rad * (g.gamma1 * g.gamma2 * g.gamma3 - g.gamma1 - g.gamma3) /
           (ks * g.gamma1);                                             // (4.9)
  p.Ki = p.Rg * g.gamma3 * w_ae * w_ae / (ks * g.gamma1 * p.beta);      // (4.10)
  p.Kp = p.Rg * g.gamma3 * std::sqrt(g.gamma2) * w_ae / (ks * p.beta);  // (4.11)
  return p;
}

Errc::Params design_errc_binomial(const PlantParams& nominal, double Ken_Nm_rad) {
  nominal.validate();
  require_positive("errc.Ken_Nm_rad", Ken_Nm_rad);
  Errc::Params p;
  p.Rg = nominal.Rg;
  p.beta = 4.0 * Ken_Nm_rad / nominal.Ks_Nm_rad;                // (4.13)
  p.Ki = nominal.Rg / (4.0 * nominal.Jl_kgm2);                  // (4.14)
  p.Kp = nominal.Rg / std::sqrt(Ken_Nm_rad * nominal.Jl_kgm2);  // (4.15)
  return p;
}

ErrcFrequencies errc_frequencies(const PlantParams& nominal, double Ken_Nm_rad,
                                 const Errc::Params& gains) {
  nominal.validate();
  require_positive("errc.Ken_Nm_rad", Ken_Nm_rad);
  gains.validate();
  const double jl = nominal.Jl_kgm2;
  ErrcFrequencies f;
  f.omega_ae_rad_s = std::sqrt(Ken_Nm_rad / jl);
  f.omega_re_plant_rad_s = std::sqrt((Ken_Nm_rad + nominal.Ks_Nm_rad) / jl);
  f.omega_re_errc_rad_s = std::sqrt((Ken_Nm_rad + gains.beta * nominal.Ks_Nm_rad) / jl);  // (4.5)
  f.H_r = f.omega_re_errc_rad_s / f.omega_ae_rad_s;                                       // (4.12)
  f.tau_c_s = gains.Kp / gains.Ki;                                                        // (4.17)
  return f;
}

ForceImpulse::Params design_force_impulse(const PlantParams& nominal, double Ken_Nm_rad) {
  nominal.validate();
  require_positive("force_impulse.Ken_Nm_rad", Ken_Nm_rad);
  const double w_ae = std::sqrt(Ken_Nm_rad / nominal.Jl_kgm2);
  ForceImpulse::Params p;
  p.Rg = nominal.Rg;
  p.beta = 4.0 * Ken_Nm_rad / nominal.Ks_Nm_rad;                   // (5.5)
  p.Kp = w_ae * w_ae * nominal.Rg / (p.beta * nominal.Ks_Nm_rad);  // (5.6)
  p.Kv = 4.0 * w_ae * nominal.Rg / (p.beta * nominal.Ks_Nm_rad);   // (5.7)
  return p;
}

VelocityPi::Params design_velocity_pi(const PlantParams& nominal, double omega_n_rad_s,
                                      double zeta) {
  nominal.validate();
  require_positive("velocity_pi.omega_n_rad_s", omega_n_rad_s);
  require_positive("velocity_pi.zeta", zeta);
  VelocityPi::Params p;
  p.Kps_A_s_rad = (2.0 * zeta * omega_n_rad_s * nominal.Jm_kgm2 - nominal.Dm_Nms_rad) /
                  nominal.Kt_Nm_A;                                                  // (4.2)
  p.Kis_A_rad = nominal.Jm_kgm2 * omega_n_rad_s * omega_n_rad_s / nominal.Kt_Nm_A;  // (4.3)
  if (!(p.Kps_A_s_rad > 0.0)) {
    throw std::invalid_argument("velocity_pi.zeta: 2 zeta omega_n J_mn must exceed D_mn");
  }
  return p;
}

Lvob::Params design_lvob(const PlantParams& nominal, double g_wl_rad_s) {
  nominal.validate();
  require_positive("lvob.g_wl_rad_s", g_wl_rad_s);
  const double g = g_wl_rad_s;
  const double ks = nominal.Ks_Nm_rad;
  // (s + g)^3 = s^3 + k1 s^2 - k2 K_sn s - k3 K_sn
  return {3.0 * g, -3.0 * g * g / ks, -g * g * g / ks, ks, nominal.Rg};
}

}  // namespace jointrig
