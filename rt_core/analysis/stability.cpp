#include "rt_core/analysis/stability.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>

namespace jointrig::analysis {

PoleReport pole_report(const StateSpace& sys) {
  PoleReport r;
  const Eigen::VectorXcd p = sys.poles();
  r.poles.assign(p.data(), p.data() + p.size());
  const bool discrete = sys.is_discrete();
  std::sort(r.poles.begin(), r.poles.end(), [&](auto a, auto b) {
    const double ka = discrete ? std::abs(std::arg(a)) : std::abs(a);
    const double kb = discrete ? std::abs(std::arg(b)) : std::abs(b);
    return ka != kb ? ka < kb : a.imag() < b.imag();
  });
  double scale = 1.0;
  r.worst = discrete ? 0.0 : -std::numeric_limits<double>::infinity();
  for (const auto& z : r.poles) {
    r.worst = std::max(r.worst, discrete ? std::abs(z) : z.real());
    scale = std::max(scale, std::abs(z));
  }
  const double tol = discrete ? 1e-7 : 1e-7 * scale;
  const double margin = discrete ? 1.0 - r.worst : -r.worst;  // > 0: inside
  r.stable = margin > tol;
  r.marginal = !r.stable && margin >= -tol;
  return r;
}

KeBoundary ke_boundary(const std::function<bool(double)>& stable_at, double min_ratio,
                       double max_ratio, double rel_tol) {
  if (!(min_ratio > 0.0 && min_ratio < 1.0)) {
    throw std::invalid_argument("ke_boundary: min_ratio must be in (0, 1)");
  }
  if (!(max_ratio > 1.0) || !std::isfinite(max_ratio)) {
    throw std::invalid_argument("ke_boundary: max_ratio must be finite and greater than 1");
  }
  if (!(rel_tol > 0.0)) throw std::invalid_argument("ke_boundary: rel_tol must be positive");
  KeBoundary b{std::nullopt, std::nullopt, min_ratio, max_ratio, stable_at(1.0), std::nullopt};
  // stable at `good`, unstable at `bad`: bisect in log until they agree to rel_tol.
  const auto refine = [&](double good, double bad) {
    while (std::abs(bad / good - 1.0) > rel_tol) {
      const double m = std::sqrt(good * bad);
      (stable_at(m) ? good : bad) = m;
    }
    return bad;
  };
  double anchor = 1.0;
  double below = 0.0;  // a known unstable ratio below the anchor (0: none scanned)
  if (!b.nominal_stable) {
    for (double r = min_ratio;; r = std::min(2.0 * r, max_ratio)) {
      if (stable_at(r)) {
        b.anchor = r;
        break;
      }
      if (r >= max_ratio) return b;  // no stable ratio on the scan
      below = r;
    }
    anchor = *b.anchor;
  } else {
    b.anchor = 1.0;
  }
  for (double r = anchor; r < max_ratio;) {
    const double next = std::min(2.0 * r, max_ratio);
    if (!stable_at(next)) {
      b.upper = refine(r, next);
      break;
    }
    r = next;
  }
  if (below > 0.0) {
    b.lower = refine(anchor, below);
    return b;
  }
  for (double r = anchor; r > min_ratio;) {
    const double next = std::max(0.5 * r, min_ratio);
    if (!stable_at(next)) {
      b.lower = refine(r, next);
      break;
    }
    r = next;
  }
  return b;
}

}  // namespace jointrig::analysis
