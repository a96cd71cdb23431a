#include "rt_core/design/design_rrc.hpp"

#include <cmath>
#include <stdexcept>

#include "rt_core/core/check.hpp"

namespace jointrig {

std::array<double, 2> rrc_resonances_rad_s(const PlantParams& n, double ke, double alpha) {
  const double jm_rrc = n.Jm_kgm2 / alpha;  // (2.47)
  const double d2 =
      (ke + n.Ks_Nm_rad) / n.Jl_kgm2 + n.Ks_Nm_rad / (jm_rrc * n.Rg * n.Rg);  // (2.44)
  const double d0 = n.Ks_Nm_rad * ke / (jm_rrc * n.Jl_kgm2 * n.Rg * n.Rg);
  const double root = std::sqrt(d2 * d2 - 4.0 * d0);
  return {std::sqrt(0.5 * (d2 - root)), std::sqrt(0.5 * (d2 + root))};  // (2.45), (2.46)
}

RrcLtcDesign design_rrc_ltc(const PlantParams& n, double ken, const StabilityIndices& gamma) {
  n.validate();
  require_positive("rrc_ltc.Ken_Nm_rad", ken);
  require_positive("rrc_ltc.gamma1", gamma.gamma1);
  require_positive("rrc_ltc.gamma2", gamma.gamma2);
  require_positive("rrc_ltc.gamma3", gamma.gamma3);
  require_positive("rrc_ltc.gamma4", gamma.gamma4);
  const double g1 = gamma.gamma1, g2 = gamma.gamma2, g3 = gamma.gamma3, g4 = gamma.gamma4;
  const double w_ar2 = (ken + n.Ks_Nm_rad) / n.Jl_kgm2;  // (2.36)
  const double w_ae2 = ken / n.Jl_kgm2;                  // (2.37)

  RrcLtcDesign d;
  // a_2 = omega_ar^2 a_4 is fixed by the loop; with a_i = a_0 tau^i / prod gamma (RRC_DESIGN.md)
  // a_2 / a_4 = gamma_1^2 gamma_2^2 gamma_3 / tau^2, hence tau_c:
  d.tau_c_s = g1 * g2 * std::sqrt(g3) / std::sqrt(w_ar2);
  const double t = d.tau_c_s;
  d.a[5] = 1.0;
  d.a[0] = g4 * g3 * g3 * g2 * g2 * g2 * std::pow(g1, 4) / std::pow(t, 5);
  d.a[1] = d.a[0] * t;                       // tau_c = a_1 / a_0
  d.a[2] = d.a[1] * d.a[1] / (g1 * d.a[0]);  // gamma_1
  d.a[3] = d.a[2] * d.a[2] / (g2 * d.a[1]);  // gamma_2
  d.a[4] = d.a[3] * d.a[3] / (g3 * d.a[2]);  // gamma_3 (gamma_4 holds by tau_c)
  const double jm = n.Jm_kgm2, kt = n.Kt_Nm_A, ks = n.Ks_Nm_rad, rg = n.Rg;
  d.alpha = (d.a[3] - w_ar2) * jm * rg * rg / ks;  // from a_3
  if (!(d.alpha > 0.0)) {
    throw FieldError(
        "rrc_ltc.alpha",
        "rrc_ltc.alpha: the stability indices ask for alpha <= 0 (gamma3 gamma4 must exceed 1)");
  }
  d.K_vf = d.a[4] * jm / (kt * d.alpha);                                 // from a_4
  d.K_pf = (d.a[1] * jm * rg / (w_ae2 * ks * d.alpha) - 1.0 / rg) / kt;  // from a_1
  d.K_if = d.a[0] * jm * rg / (w_ae2 * ks * kt * d.alpha);               // from a_0

  const double g34 = g3 * g4;  // (2.48)
  d.H_r = std::sqrt(0.5 * g34 + std::sqrt(0.25 * g34 * g34 - ken * (g34 - 1.0) / (ken + ks)));
  d.omega_r_rrc_rad_s = std::sqrt(ks * d.alpha / (jm * rg * rg) + ks / n.Jl_kgm2);  // (2.31)
  const auto with_rrc = rrc_resonances_rad_s(n, ken, d.alpha);
  const auto without = rrc_resonances_rad_s(n, ken, 1.0);
  d.omega_r1_rrc_rad_s = with_rrc[0];
  d.omega_r2_rrc_rad_s = with_rrc[1];
  d.omega_r1_rad_s = without[0];
  d.omega_r2_rad_s = without[1];
  return d;
}

}  // namespace jointrig
