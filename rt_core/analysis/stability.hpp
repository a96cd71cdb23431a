#pragma once
// Closed-loop poles and stability, and the K_e stability boundary of a controller.

#include <complex>
#include <functional>
#include <optional>
#include <vector>

#include "rt_core/state_space.hpp"

namespace jointrig::analysis {

struct PoleReport {
  std::vector<std::complex<double>> poles;  ///< s-plane [rad/s], or z-plane if discrete
  /// Asymptotically stable: every pole in the open left half plane (inside the unit circle) by
  /// more than the tolerance below.
  bool stable = false;
  /// Not stable, but no pole beyond the tolerance on the wrong side: a pole on the boundary
  /// (e.g. a disturbance observer's estimate, which is a pure integrator in closed loop).
  bool marginal = false;
  /// Continuous: the largest real part [rad/s]; discrete: the largest |z|.
  double worst = 0.0;
};

/// Poles of `closed_loop` (continuous or discrete), sorted by increasing |s| (or angle of z).
/// A pole counts as on the stability boundary when its real part is within
/// 1e-7 * max(1, max |s|) of zero (continuous) or |z| within 1e-7 of one (discrete): the
/// eigenvalues of a structurally marginal loop come out as rounding noise on either side, of the
/// order of sqrt(machine epsilon) for a repeated pole (a free load's rigid-body mode).
PoleReport pole_report(const StateSpace& closed_loop);

struct KeBoundary {
  /// Smallest K_e / K_en above 1 at which the loop is no longer stable; empty if it stays
  /// stable up to max_ratio.
  std::optional<double> upper;
  /// Largest K_e / K_en below 1 at which it is no longer stable; empty if stable down to
  /// min_ratio.
  std::optional<double> lower;
  double min_ratio = 0.0;
  double max_ratio = 0.0;
};

/// Searches the K_e / K_en stability boundaries of `stable_at(ratio)` outward from ratio 1 (which
/// must be stable): a geometric scan by factors of 2 up to max_ratio and down to min_ratio, then
/// bisection in log ratio to relative precision rel_tol. Only the first boundary on each side is
/// found. Throws std::invalid_argument if the nominal loop is unstable or a bound is bad.
KeBoundary ke_boundary(const std::function<bool(double)>& stable_at, double min_ratio = 1e-4,
                       double max_ratio = 1e4, double rel_tol = 1e-6);

}  // namespace jointrig::analysis
