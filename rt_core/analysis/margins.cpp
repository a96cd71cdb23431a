#include "rt_core/analysis/margins.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <stdexcept>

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

// Bisection in log omega for the root of f between a and b (f(a), f(b) of opposite sign).
template <typename F>
double bisect(double a, double b, double fa, F f) {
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
  return std::sqrt(a * b);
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

std::vector<double> refined_grid(const StateSpace& sys, std::span<const double> grid) {
  std::vector<double> w(grid.begin(), grid.end());
  if (grid.empty()) return w;
  const double lo = grid.front();
  const double hi = grid.back();
  std::vector<std::complex<double>> features = siso_zeros(sys);
  const Eigen::VectorXcd p = sys.poles();
  for (Eigen::Index i = 0; i < p.size(); ++i) features.push_back(p(i));
  for (auto f : features) {
    if (sys.is_discrete()) f = std::log(f) / sys.period_s;  // z -> s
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

  LoopMargins m;
  for (std::size_t i = 0; i + 1 < h.size(); ++i) {
    const double a = w[i];
    const double b = w[i + 1];
    // Gain crossover: |L| passes through 1.
    const double ga = db(h[i]);
    const double gb = db(h[i + 1]);
    if ((ga < 0.0) != (gb < 0.0) && std::isfinite(ga) && std::isfinite(gb)) {
      const double wc = bisect(a, b, ga, [&](double x) { return db(fr.siso_at(x)); });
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
      const double wp = bisect(a, b, pa - target, f);
      const std::complex<double> hp = fr.siso_at(wp);
      // A continuous crossing ends on the target phase; a jump (|L| = 0 or inf) does not.
      if (std::abs(phase_near(hp, target) - target) < 1.0) {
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

}  // namespace jointrig::analysis
