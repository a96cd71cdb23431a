#pragma once
// Gain and phase margins of a SISO loop transfer function L (negative feedback, closed loop
// L / (1 + L)), with every crossover:
//  - a phase crossover is a frequency where arg L = -180 deg (mod 360); its gain margin is
//    GM = -20 log10 |L| [dB], negative when |L| > 1 there (a loop that is unstable for that
//    reason, e.g. Table 2.1 at K_e = 5.5 K_en);
//  - a gain crossover is a frequency where |L| = 1; its phase margin is PM = 180 + arg L [deg],
//    wrapped into (-180, 180].
// Where there is more than one crossover, every one is reported. The headline figure is the
// crossover of lowest frequency: the convention of the dissertation's tables (Table 2.1 at
// 5.0-5.5 K_en, where a resonance lifts |L| above 0 dB again, lists the phase margin at the
// first gain crossover; Table 4.2 lists the gain margin at the first phase crossover, just
// below omega_ae, though a higher one has less). The crossover with the smallest |margin| is
// reported beside it.
//
// Crossovers are searched on the given grid, augmented near the loop's lightly damped poles and
// zeros (so that a narrow resonance or anti-resonance between two grid points is not missed),
// and refined by bisection on the exact response. A phase "crossover" at a discontinuity of the
// phase (an undamped zero or pole on the imaginary axis, where |L| is 0 or infinite) is not one,
// and is dropped: a zero or pole with damping ratio zeta < 1e-6 counts as on the axis (rounding
// leaves the ERRC's +-j omega_ae at zeta ~ 1e-11), and a crossing within 1000 zeta (at least
// 1e-9, relative) of its frequency is its phase jump.

#include <optional>
#include <span>
#include <vector>

#include "rt_core/linear/state_space.hpp"

namespace jointrig::analysis {

struct Crossover {
  double omega_rad_s = 0.0;
  double margin = 0.0;  ///< gain margin [dB] at a phase crossover, phase margin [deg] at a gain one
};

struct LoopMargins {
  std::vector<Crossover> phase_crossovers;         ///< GM [dB] at each arg L = -180 (mod 360)
  std::vector<Crossover> gain_crossovers;          ///< PM [deg] at each |L| = 1
  std::optional<Crossover> gain_margin;            ///< headline: lowest-frequency phase crossover
  std::optional<Crossover> phase_margin;           ///< headline: lowest-frequency gain crossover
  std::optional<Crossover> smallest_gain_margin;   ///< phase crossover with the smallest |GM|
  std::optional<Crossover> smallest_phase_margin;  ///< gain crossover with the smallest |PM|
};

/// Transmission zeros of a SISO system (finite generalized eigenvalues of the Rosenbrock pencil
/// [[A, B], [C, D]] - lambda [[I, 0], [0, 0]]).
std::vector<std::complex<double>> siso_zeros(const StateSpace& sys);

/// `grid` plus, for each pole and zero p of `sys` with |p| inside the grid's range, points at
/// |p| (1 + k zeta) for a ladder of k, zeta = |Re p| / |p| (at least 1e-9): sorted, unique.
std::vector<double> refined_grid(const StateSpace& sys, std::span<const double> grid);

struct Peak {
  double omega_rad_s = 0.0;
  double magnitude = 0.0;  ///< |G(j omega)| (not dB)
  bool at_edge = false;    ///< the maximum is at the grid's first or last frequency
};

/// max |G| of a SISO system over [grid.front(), grid.back()], independent of the grid's density:
/// sampled on refined_grid(), then a golden-section search in log omega around each sampled
/// local maximum (to a relative 1e-14 in omega). At the grid's edge it is the edge's value,
/// flagged: the system may grow beyond the band.
Peak peak_gain(const StateSpace& sys, std::span<const double> grid);

/// The lowest frequency in [grid.front(), grid.back()] at which |G| of a SISO system passes from
/// at least `level` to below it (on refined_grid(), then bisection in log omega): e.g. the
/// -3 dB bandwidth with level = |G(0)| / sqrt(2). Empty if it does not within the band.
std::optional<double> first_fall_below(const StateSpace& sys, std::span<const double> grid,
                                       double level);

/// Margins of `loop` (SISO, continuous or discrete) over the grid `omegas_rad_s` (increasing).
LoopMargins margins(const StateSpace& loop, std::span<const double> omegas_rad_s);

}  // namespace jointrig::analysis
