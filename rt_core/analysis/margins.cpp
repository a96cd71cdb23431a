#include "rt_core/analysis/margins.hpp"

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

LoopMargins margins(const StateSpace& loop, std::span<const double> w) {
  if (loop.inputs() != 1 || loop.outputs() != 1) {
    throw std::invalid_argument("margins: the loop transfer function must be SISO");
  }
  if (w.size() < 2) throw std::invalid_argument("margins: points must be at least 2");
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
      m.phase_crossovers.push_back({wp, -db(fr.siso_at(wp))});
    }
  }
  m.gain_margin = smallest(m.phase_crossovers);
  m.phase_margin = smallest(m.gain_crossovers);
  return m;
}

}  // namespace jointrig::analysis
