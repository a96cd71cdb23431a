#include "rt_core/design/design_ttc.hpp"

#include <cmath>
#include <stdexcept>
#include <string>

#include "rt_core/core/check.hpp"

namespace jointrig {

std::vector<double> pole_polynomial(const std::vector<double>& poles, std::size_t count,
                                    const std::string& field) {
  if (poles.size() != count) {
    throw FieldError(field, field + ": expected " + std::to_string(count) + " poles, got " +
                                std::to_string(poles.size()));
  }
  // Ascending coefficients of the product, starting from the polynomial 1.
  std::vector<double> c{1.0};
  for (std::size_t i = 0; i < poles.size(); ++i) {
    const double p = poles[i];
    if (!std::isfinite(p) || p <= 0.0) {
      throw FieldError(field, field + ": pole " + std::to_string(i + 1) +
                                  " must be positive and finite [rad/s] (got " + format_number(p) +
                                  ")");
    }
    std::vector<double> next(c.size() + 1, 0.0);
    for (std::size_t k = 0; k < c.size(); ++k) {
      next[k] += p * c[k];  // times (s + p)
      next[k + 1] += c[k];
    }
    c = std::move(next);
  }
  c.pop_back();  // the monic leading 1
  return c;
}

namespace {

// omega_r^2 = K_s / (J_m R_g^2) + K_s / J_l and c = K_s K_t / (J_m R_g), nominal values.
double omega_r_squared(const PlantParams& p) {
  return p.Ks_Nm_rad / (p.Jm_kgm2 * p.Rg * p.Rg) + p.Ks_Nm_rad / p.Jl_kgm2;
}
double current_to_torque_gain(const PlantParams& p) {
  return p.Ks_Nm_rad * p.Kt_Nm_A / (p.Jm_kgm2 * p.Rg);
}

}  // namespace

TtcIpDesign design_ttc_ip(const PlantParams& n, const std::vector<double>& poles) {
  n.validate();
  const std::vector<double> g = pole_polynomial(poles, 3, "controller.poles_rad_s");
  TtcIpDesign d;
  d.g_t0 = g[0];
  d.g_t1 = g[1];
  d.g_t2 = g[2];
  const double k = n.Jm_kgm2 * n.Rg / (n.Ks_Nm_rad * n.Kt_Nm_A);
  d.K_i1 = k * d.g_t0;                            // (3.19)
  d.K_pt = k * (d.g_t1 - omega_r_squared(n));     // (3.20)
  d.f_s = n.Jm_kgm2 * n.Rg / n.Kt_Nm_A * d.g_t2;  // (3.21)
  return d;
}

TtcPidDesign design_ttc_pid(const PlantParams& n, const std::vector<double>& poles) {
  n.validate();
  const std::vector<double> g = pole_polynomial(poles, 4, "controller.poles_rad_s");
  TtcPidDesign d;
  d.g_t0 = g[0];
  d.g_t1 = g[1];
  d.g_t2 = g[2];
  d.g_t3 = g[3];
  const double c = current_to_torque_gain(n);
  const double wr2 = omega_r_squared(n);
  d.g_pd_rad_s = d.g_t3;                                  // (A.9)
  const double k = 1.0 / (c * d.g_pd_rad_s);              // J R_g / (K_s K_t g_pd)
  d.K_i = k * d.g_t0;                                     // (A.6)
  d.K_p = k * (d.g_t1 - c * d.K_i - wr2 * d.g_pd_rad_s);  // (A.7)
  d.K_d = k * (d.g_t2 - (c * d.K_p + wr2));               // (A.8)
  return d;
}

}  // namespace jointrig
