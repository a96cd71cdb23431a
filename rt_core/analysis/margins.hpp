#pragma once
// Gain and phase margins of a SISO loop transfer function L (negative feedback, closed loop
// L / (1 + L)), with every crossover:
//  - a phase crossover is a frequency where arg L = -180 deg (mod 360); its gain margin is
//    GM = -20 log10 |L| [dB], negative when |L| > 1 there (a loop that is unstable for that
//    reason, e.g. Table 2.1 at K_e = 5.5 K_en);
//  - a gain crossover is a frequency where |L| = 1; its phase margin is PM = 180 + arg L [deg],
//    wrapped into (-180, 180].
// Where there is more than one crossover, every one is reported, and the headline figure is the
// one with the smallest |margin| (the crossover nearest to instability, as MATLAB's margin()).
// Crossovers are found on a log-spaced grid and refined by bisection on the exact response.

#include <optional>
#include <span>
#include <vector>

#include "rt_core/state_space.hpp"

namespace jointrig::analysis {

struct Crossover {
  double omega_rad_s = 0.0;
  double margin = 0.0;  ///< gain margin [dB] at a phase crossover, phase margin [deg] at a gain one
};

struct LoopMargins {
  std::vector<Crossover> phase_crossovers;  ///< GM [dB] at each arg L = -180 (mod 360)
  std::vector<Crossover> gain_crossovers;   ///< PM [deg] at each |L| = 1
  std::optional<Crossover> gain_margin;     ///< headline: smallest |GM| of phase_crossovers
  std::optional<Crossover> phase_margin;    ///< headline: smallest |PM| of gain_crossovers
};

/// Margins of `loop` (SISO, continuous or discrete) over the grid `omegas_rad_s` (increasing).
LoopMargins margins(const StateSpace& loop, std::span<const double> omegas_rad_s);

}  // namespace jointrig::analysis
