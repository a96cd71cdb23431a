#include "rt_core/analysis/margins.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <stdexcept>
#include <utility>

#include "rt_core/analysis/frequency_response.hpp"

namespace jointrig::analysis {

namespace {

constexpr double kDeg = 180.0 / std::numbers::pi;
constexpr int kBisections = 60;

double db(std::complex<double> h) {
  return 20.0 * std::log10(std::abs(h));
}

// arg h [deg] on the branch nearest to `near`.
double phase_near(std::complex<double> h, double near) {
  const double p = std::arg(h) * kDeg;
  return p + 360.0 * std::round((near - p) / 360.0);
}

struct Bracket {
  double lo, hi;
  [[nodiscard]] double mid() const { return std::sqrt(lo * hi); }
};

// Bisection in log omega for the root of f between a and b (f(a), f(b) of opposite sign); the
// final bracket, which holds the sign change.
template <typename F>
Bracket bisect(double a, double b, double fa, F f) {
  for (int i = 0; i < kBisections; ++i) {
    const double m = std::sqrt(a * b);
    const double fm = f(m);
    if ((fm < 0.0) == (fa < 0.0)) {
      a = m;
      fa = fm;
    } else {
      b = m;
    }
  }
  return {a, b};
}

// Golden-section search for the maximum of f over [a, b] in log omega; the best point seen.
template <typename F>
std::pair<double, double> golden_max(double a, double b, F f) {
  constexpr double kInvPhi = 0.6180339887498949;
  double la = std::log(a), lb = std::log(b);
  double l1 = lb - kInvPhi * (lb - la), l2 = la + kInvPhi * (lb - la);
  double f1 = f(std::exp(l1)), f2 = f(std::exp(l2));
  for (int i = 0; i < 80 && lb - la > 1e-14 * std::max(1.0, std::abs(la)); ++i) {
    if (f1 < f2) {
      la = l1;
      l1 = l2;
      f1 = f2;
      l2 = la + kInvPhi * (lb - la);
      f2 = f(std::exp(l2));
    } else {
      lb = l2;
      l2 = l1;
      f2 = f1;
      l1 = lb - kInvPhi * (lb - la);
      f1 = f(std::exp(l1));
    }
  }
  return f1 >= f2 ? std::pair{std::exp(l1), f1} : std::pair{std::exp(l2), f2};
}

std::optional<Crossover> smallest(const std::vector<Crossover>& c) {
  std::optional<Crossover> best;
  for (const auto& x : c) {
    if (!best || std::abs(x.margin) < std::abs(best->margin)) best = x;
  }
  return best;
}

}  // namespace

std::vector<std::complex<double>> siso_zeros(const StateSpace& sys) {
  const Eigen::Index n = sys.states();
  if (sys.inputs() != 1 || sys.outputs() != 1) {
    throw std::invalid_argument("zeros: the system must be SISO");
  }
  if (n == 0) return {};
  Eigen::MatrixXd m(n + 1, n + 1), e = Eigen::MatrixXd::Zero(n + 1, n + 1);
  m << sys.A, sys.B, sys.C, sys.D;
  e.topLeftCorner(n, n).setIdentity();
  Eigen::GeneralizedEigenSolver<Eigen::MatrixXd> ges(m, e, false);
  std::vector<std::complex<double>> z;
  const double scale = std::max(1.0, m.cwiseAbs().maxCoeff());
  for (Eigen::Index i = 0; i < n + 1; ++i) {
    const std::complex<double> alpha = ges.alphas()(i);
    const double beta = ges.betas()(i);
    if (std::abs(beta) * 1e12 * scale > std::abs(alpha) && beta != 0.0) z.push_back(alpha / beta);
  }
  return z;
}

namespace {

// Poles and zeros of `sys` in the s-plane [rad/s] (z -> log(z) / Ts if discrete).
std::vector<std::complex<double>> features(const StateSpace& sys) {
  std::vector<std::complex<double>> f = siso_zeros(sys);
  const Eigen::VectorXcd p = sys.poles();
  for (Eigen::Index i = 0; i < p.size(); ++i) f.push_back(p(i));
  if (sys.is_discrete()) {
    for (auto& x : f) x = std::log(x) / sys.period_s;
  }
  return f;
}

// A zero or pole this close to the imaginary axis (damping ratio) is taken as on it: the phase
// jumps by 180 deg there (the ERRC's +-j omega_ae come out with |Re| / |s| ~ 1e-11).
constexpr double kUndamped = 1e-6;

}  // namespace

std::vector<double> refined_grid(const StateSpace& sys, std::span<const double> grid) {
  std::vector<double> w(grid.begin(), grid.end());
  if (grid.empty()) return w;
  const double lo = grid.front();
  const double hi = grid.back();
  for (const auto f : features(sys)) {
    const double w0 = std::abs(f);
    if (!std::isfinite(w0) || w0 < lo || w0 > hi) continue;
    const double zeta = std::max(std::abs(f.real()) / w0, 1e-9);
    w.push_back(w0);
    for (const double k : {0.25, 0.5, 1.0, 2.0, 4.0, 8.0}) {
      for (const double sign : {-1.0, 1.0}) {
        const double x = w0 * (1.0 + sign * std::min(k * zeta, 0.5));
        if (x > lo && x < hi) w.push_back(x);
      }
    }
  }
  std::sort(w.begin(), w.end());
  w.erase(std::unique(w.begin(), w.end()), w.end());
  return w;
}

LoopMargins margins(const StateSpace& loop, std::span<const double> grid) {
  if (loop.inputs() != 1 || loop.outputs() != 1) {
    throw std::invalid_argument("margins: the loop transfer function must be SISO");
  }
  if (grid.size() < 2) throw std::invalid_argument("margins: points must be at least 2");
  const std::vector<double> w = refined_grid(loop, grid);
  const FrequencyResponse fr(loop);
  const auto h = fr.siso(w);
  const std::vector<double> ph = unwrapped_phase_deg(h);
  // The zeros and poles on the imaginary axis: the phase jumps by 180 deg at each, over a
  // relative width of about its damping ratio zeta (numerically ~1e-11 rather than 0), so a
  // "crossing" within 1000 zeta (at least 1e-9) of one is that jump, not a crossover.
  std::vector<std::pair<double, double>> jumps;  // omega, half-width
  for (const auto f : features(loop)) {
    const double w0 = std::abs(f);
    if (std::isfinite(w0) && w0 > 0.0 && std::abs(f.real()) < kUndamped * w0) {
      jumps.emplace_back(w0, 1e3 * std::max(std::abs(f.real()) / w0, 1e-9) * w0);
    }
  }
  const auto at_jump = [&](double x) {
    return std::any_of(jumps.begin(), jumps.end(),
                       [&](const auto& j) { return std::abs(x - j.first) <= j.second; });
  };
  LoopMargins m;
  for (std::size_t i = 0; i + 1 < h.size(); ++i) {
    const double a = w[i];
    const double b = w[i + 1];
    // Gain crossover: |L| passes through 1.
    const double ga = db(h[i]);
    const double gb = db(h[i + 1]);
    if ((ga < 0.0) != (gb < 0.0) && std::isfinite(ga) && std::isfinite(gb)) {
      const double wc = bisect(a, b, ga, [&](double x) { return db(fr.siso_at(x)); }).mid();
      const double p = std::arg(fr.siso_at(wc)) * kDeg + 180.0;
      const double pm = p - 360.0 * std::ceil((p - 180.0) / 360.0);  // into (-180, 180]
      m.gain_crossovers.push_back({wc, pm});
    }
    // Phase crossover: the unwrapped phase passes through -180 + 360 k.
    const double ka = std::floor((ph[i] + 180.0) / 360.0);
    const double kb = std::floor((ph[i + 1] + 180.0) / 360.0);
    if (ka != kb) {
      const double target = -180.0 + 360.0 * std::max(ka, kb);
      const double pa = ph[i];
      const double pb = ph[i + 1];
      const double la = std::log(a);
      const double lb = std::log(b);
      const auto f = [&](double x) {
        const double near = pa + (pb - pa) * (std::log(x) - la) / (lb - la);
        return phase_near(fr.siso_at(x), near) - target;
      };
      const Bracket br = bisect(a, b, pa - target, f);
      const double wp = br.mid();
      const std::complex<double> hp = fr.siso_at(wp);
      // A continuous crossing ends on the target phase, and the phase barely moves across the
      // final bracket (a relative width of about 2^-60 of the grid step). At a jump (an
      // undamped zero or pole, |L| = 0 or inf there, e.g. the ERRC's +-j omega_ae) the
      // bracket's ends differ by about 180 deg, and the midpoint's phase is rounding noise.
      const double across =
          std::abs(phase_near(fr.siso_at(br.hi), target) - phase_near(fr.siso_at(br.lo), target));
      if (std::abs(phase_near(hp, target) - target) < 1.0 && across < 1.0 && !at_jump(wp)) {
        m.phase_crossovers.push_back({wp, -db(hp)});
      }
    }
  }
  if (!m.phase_crossovers.empty()) m.gain_margin = m.phase_crossovers.front();
  if (!m.gain_crossovers.empty()) m.phase_margin = m.gain_crossovers.front();
  m.smallest_gain_margin = smallest(m.phase_crossovers);
  m.smallest_phase_margin = smallest(m.gain_crossovers);
  return m;
}

Peak peak_gain(const StateSpace& sys, std::span<const double> grid) {
  if (sys.inputs() != 1 || sys.outputs() != 1) {
    throw std::invalid_argument("peak gain: the system must be SISO");
  }
  if (grid.size() < 2) throw std::invalid_argument("peak gain: points must be at least 2");
  const std::vector<double> w = refined_grid(sys, grid);
  const FrequencyResponse fr(sys);
  const auto h = fr.siso(w);
  std::vector<double> mag(h.size());
  for (std::size_t i = 0; i < h.size(); ++i) mag[i] = std::abs(h[i]);
  const auto top = std::max_element(mag.begin(), mag.end());
  const auto i_top = static_cast<std::size_t>(top - mag.begin());
  Peak best{w[i_top], *top, i_top == 0 || i_top + 1 == w.size()};
  if (!std::isfinite(*top) || *top == 0.0) return best;
  const auto f = [&](double x) { return std::abs(fr.siso_at(x)); };
  // Every interior local maximum within a factor 2 of the sampled top: the refined grid puts
  // points within a fraction of the damping ratio of every resonance, so the sampled value of
  // the true peak is close to it, and the bracket [w_{i-1}, w_{i+1}] holds it.
  for (std::size_t i = 1; i + 1 < w.size(); ++i) {
    if (!(mag[i] > mag[i - 1] && mag[i] >= mag[i + 1] && mag[i] >= 0.5 * *top)) continue;
    const auto [x, v] = golden_max(w[i - 1], w[i + 1], f);
    if (v > best.magnitude) best = {x, v, false};
  }
  return best;
}

std::optional<double> first_fall_below(const StateSpace& sys, std::span<const double> grid,
                                       double level) {
  if (sys.inputs() != 1 || sys.outputs() != 1) {
    throw std::invalid_argument("bandwidth: the system must be SISO");
  }
  if (grid.size() < 2) throw std::invalid_argument("bandwidth: points must be at least 2");
  const std::vector<double> w = refined_grid(sys, grid);
  const FrequencyResponse fr(sys);
  const auto h = fr.siso(w);
  const auto f = [&](double x) { return std::abs(fr.siso_at(x)) - level; };
  for (std::size_t i = 0; i + 1 < w.size(); ++i) {
    const double fa = std::abs(h[i]) - level;
    if (fa >= 0.0 && std::abs(h[i + 1]) - level < 0.0) return bisect(w[i], w[i + 1], fa, f).mid();
  }
  return std::nullopt;
}

}  // namespace jointrig::analysis
