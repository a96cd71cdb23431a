#pragma once
// Robust stability against a K_e variation by the small-gain theorem, (2.58)-(2.64) and
// (4.47)-(4.49): with the nominal loop L_n (K_e = K_en) and the loop L at another K_e,
//
//   Delta(s) = (L(s) - L_n(s)) / L_n(s)        multiplicative variation   (2.58), (2.63), (4.48)
//   T(s)     = L_n(s) / (1 + L_n(s))           complementary sensitivity  (2.59), (2.64), (4.49)
//
// and the loop is robustly stable if |T(j w)| < |Delta(j w)^-1| at every frequency (2.61),
// i.e. ||Delta T||_inf < 1 (2.60), over the band of the given grid. The peak of |T Delta| does
// not depend on the grid's density: T Delta = (L - L_n) / (1 + L_n) is built as one state space
// and its maximum found by peak_gain() (margins.hpp: the grid refined at its poles and zeros,
// then golden-section search around each local maximum).

#include <span>
#include <vector>

#include "rt_core/linear/state_space.hpp"

namespace jointrig::analysis {

struct SmallGain {
  std::vector<double> omega_rad_s;
  std::vector<double> T_dB;          ///< 20 log10 |T(j w)|
  std::vector<double> inv_delta_dB;  ///< 20 log10 |Delta(j w)^-1| (+inf where Delta = 0)
  double worst_ratio = 0.0;          ///< max over the band of |T Delta| = |T| / |Delta^-1|
  double worst_omega_rad_s = 0.0;    ///< where it is reached
  bool worst_at_edge = false;        ///< at the band's first or last frequency
  bool holds = false;                ///< worst_ratio < 1
};

/// T Delta = (L - L_n) / (1 + L_n) as a state space (order of L plus twice that of L_n).
StateSpace t_delta(const StateSpace& nominal, const StateSpace& perturbed);

/// Small-gain check of `perturbed` against `nominal` (SISO loop transfer functions, same
/// period) over [omegas.front(), omegas.back()]; the curves are on `omegas_rad_s`.
SmallGain small_gain(const StateSpace& nominal, const StateSpace& perturbed,
                     std::span<const double> omegas_rad_s);

}  // namespace jointrig::analysis
