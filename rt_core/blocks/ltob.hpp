#pragma once
// Load-side torque observer (LTOB), Section 2.3.3, (2.12)-(2.25): a full-order observer of the
// load side with the state x_l = [tau_s, omega_l, tau_l^ext]^T (2.14), driven by the motor
// velocity and corrected by the measured torsion torque:
//
//   x_l_hat' = A_dl x_l_hat + B_dl u_dl,   y_dl = C_dl x_l_hat = tau_l^ext_hat   (2.19)-(2.20)
//   u_dl = [omega_m, tau_s]^T                                                     (2.22)
//   A_dl = [[-(l1 + l2 + l3),                  -K_sn, 0       ],
//           [(l1 l2 + l2 l3 + l3 l1) / K_sn,     0,    -1/J_ln ],
//           [-J_ln l1 l2 l3 / K_sn,              0,     0      ]]                 (2.23)
//   B_dl = [[K_sn / R_g, l1 + l2 + l3                      ],
//           [0,          1/J_ln - (l1 l2 + l2 l3 + l3 l1)/K_sn],
//           [0,          J_ln l1 l2 l3 / K_sn              ]]                     (2.24)
//   C_dl = [0, 0, 1]                                                              (2.25)
//
// with l1 = l2 = l3 = g_dl. det(sI - A_dl) = (s + l1)(s + l2)(s + l3), and as a transfer function
//
//   tau_l^ext_hat = g_dl^3 / (s + g_dl)^3 (tau_s + J_ln s^2 tau_s / K_sn - J_ln s omega_m / R_g),
//
// i.e. tau_s - J_ln a_l with a_l reconstructed from the spring, filtered by a binomial low pass:
// on a plant that matches the nominal model, tau_l^ext_hat / tau_l^ext = g_dl^3 / (s + g_dl)^3.
// Inputs [omega_m [rad/s], tau_s [N m]], output tau_l^ext_hat [N m]; no feedthrough.

#include "rt_core/linear/lti.hpp"
#include "rt_core/linear/state_space.hpp"

namespace jointrig {

class Ltob {
 public:
  struct Params {
    double g_dl_rad_s = 0.0;  ///< g_dl = l1 = l2 = l3, observer bandwidth [rad/s]
    double Ks_Nm_rad = 0.0;   ///< K_sn, nominal torsion stiffness [N m / rad]
    double Jl_kgm2 = 0.0;     ///< J_ln, nominal load-side inertia [kg m^2]
    double Rg = 0.0;          ///< R_g, gear ratio [-]
    void validate() const;
  };

  static StateSpace model(const Params& p);

  Ltob(const Params& p, double period_s);
  /// Estimated external torque tau_l^ext_hat [N m] of this sample.
  double step(double omega_m_rad_s, double tau_s_Nm) noexcept;
  void reset() noexcept { lti_.reset(); }

 private:
  DiscreteLti lti_;
};

/// The observer dynamics (2.19), (2.23), (2.24) shared by the LTOB and the VDO (3.4), (3.8), (3.9):
/// A_dl and B_dl for the state [tau_s_hat, omega_l_hat, tau_l^ext_hat], without C and D.
/// Expects validated parameters.
void load_side_observer_matrices(double g_dl_rad_s, double Ks_Nm_rad, double Jl_kgm2, double Rg,
                                 Eigen::MatrixXd& a, Eigen::MatrixXd& b);

}  // namespace jointrig
