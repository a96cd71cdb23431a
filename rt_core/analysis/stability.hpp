#pragma once
// Closed-loop poles and stability, and the K_e stability boundary of a controller.

#include <complex>
#include <functional>
#include <optional>
#include <vector>

#include "rt_core/linear/state_space.hpp"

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
  /// Smallest K_e / K_en above the anchor at which the loop is no longer stable; empty if it
  /// stays stable up to max_ratio (or no anchor was found).
  std::optional<double> upper;
  /// Largest K_e / K_en below the anchor at which it is no longer stable; empty if stable down
  /// to min_ratio (or no anchor was found).
  std::optional<double> lower;
  double min_ratio = 0.0;
  double max_ratio = 0.0;
  /// Whether the loop is stable at K_e = K_en (ratio 1).
  bool nominal_stable = false;
  /// The stable ratio the range is searched around: 1 if the nominal loop is stable, else the
  /// lowest of min_ratio * 2^k (k = 0, 1, ...; and max_ratio) at which it is (a controller
  /// designed for the free load); empty if none is: no stable range found.
  std::optional<double> anchor;
};

/// Searches the K_e / K_en stability range of `stable_at(ratio)` around an anchor (1 if stable
/// there, else the first stable ratio of a scan from min_ratio upward by factors of 2; a stable
/// range narrower than a factor of 2 can be missed by that scan): a geometric scan by factors of
/// 2 from the anchor up to max_ratio and down to min_ratio, then bisection in log ratio to
/// relative precision rel_tol. Only the first boundary on each side of the anchor is found.
/// Throws std::invalid_argument only for a bad bound.
KeBoundary ke_boundary(const std::function<bool(double)>& stable_at, double min_ratio = 1e-4,
                       double max_ratio = 1e4, double rel_tol = 1e-6);

}  // namespace jointrig::analysis
