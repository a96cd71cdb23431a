#pragma once
// The two-spring system of Fig. 4.5 with an ideal motor-side velocity loop (G_omega_m = 1, the
// design model of Figs. 4.1, 4.14 and 5.2): input omega_m [rad/s] (= omega_m^ref), states
// [theta_m, theta_l, omega_l], outputs [tau_s [N m], omega_l [rad/s], tau_l^ext = K_e theta_l].

#include "rt_core/core/plant_params.hpp"
#include "rt_core/linear/state_space.hpp"

namespace jointrig::test {

inline StateSpace two_spring_model(const PlantParams& p, double ke) {
  const double ks = p.Ks_Nm_rad;
  Eigen::MatrixXd a(3, 3), b(3, 1), c(3, 3), d = Eigen::MatrixXd::Zero(3, 1);
  a << 0.0, 0.0, 0.0,                                        // theta_m' = omega_m
      0.0, 0.0, 1.0,                                         // theta_l' = omega_l
      ks / (p.Rg * p.Jl_kgm2), -(ks + ke) / p.Jl_kgm2, 0.0;  // J_l omega_l' = tau_s - K_e theta_l
  b << 1.0, 0.0, 0.0;
  c << ks / p.Rg, -ks, 0.0,  // tau_s = K_s (theta_m / R_g - theta_l)
      0.0, 0.0, 1.0,         //
      0.0, ke, 0.0;
  return {a, b, c, d};
}

/// Monic characteristic polynomial of A, coefficients from s^0 up (from the eigenvalues).
inline std::vector<double> characteristic_polynomial(const StateSpace& s) {
  std::vector<std::complex<double>> c = {1.0};
  for (const auto& z : s.poles()) {
    std::vector<std::complex<double>> next(c.size() + 1, 0.0);
    for (std::size_t i = 0; i < c.size(); ++i) {
      next[i + 1] += c[i];
      next[i] -= z * c[i];
    }
    c = next;
  }
  std::vector<double> out;
  for (const auto& x : c) out.push_back(x.real());
  return out;
}

}  // namespace jointrig::test
