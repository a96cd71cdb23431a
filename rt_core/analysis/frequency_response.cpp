#include "rt_core/analysis/frequency_response.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <stdexcept>
#include <string>

namespace jointrig::analysis {

namespace {

// a / b with one real division (the library's complex division is a slow out-of-line call
// that guards against overflow; the entries here are far from that range).
inline std::complex<double> divide(std::complex<double> a, std::complex<double> b) {
  const double d = std::norm(b);
  return {(a.real() * b.real() + a.imag() * b.imag()) / d,
          (a.imag() * b.real() - a.real() * b.imag()) / d};
}

}  // namespace

FrequencyResponse::FrequencyResponse(const StateSpace& sys) : period_s_(sys.period_s) {
  sys.validate("frequency response");
  D_ = sys.D;
  if (sys.states() == 0) {
    H_.resize(0, 0);
    B_.resize(0, sys.inputs());
    C_.resize(sys.outputs(), 0);
    return;
  }
  const Eigen::HessenbergDecomposition<Eigen::MatrixXd> hd(sys.A);
  H_ = hd.matrixH();
  const Eigen::MatrixXd q = hd.matrixQ();
  B_ = q.transpose() * sys.B;
  C_ = sys.C * q;
}

std::complex<double> FrequencyResponse::point(double omega) const {
  const std::complex<double> jw(0.0, omega);
  return is_discrete() ? std::exp(jw * period_s_) : jw;
}

void FrequencyResponse::solve(std::complex<double> p, Eigen::MatrixXcd& m,
                              Eigen::VectorXcd& x) const {
  using cplx = std::complex<double>;
  const Eigen::Index n = H_.rows();
  // m is column-major; only entries (i, j) with j >= i - 1 are used. Row k of the work matrix
  // below the diagonal band is never read, so only the band and above are filled.
  for (Eigen::Index j = 0; j < n; ++j) {
    const Eigen::Index last = std::min(j + 1, n - 1);
    for (Eigen::Index i = 0; i <= last; ++i) m(i, j) = -H_(i, j);
    m(j, j) += p;
  }
  // Forward elimination of the single sub-diagonal; rows k and k+1 both start at column k.
  for (Eigen::Index k = 0; k + 1 < n; ++k) {
    if (std::norm(m(k + 1, k)) > std::norm(m(k, k))) {
      for (Eigen::Index j = k; j < n; ++j) std::swap(m(k, j), m(k + 1, j));
      std::swap(x(k), x(k + 1));
    }
    const cplx below = m(k + 1, k);
    if (below == 0.0) continue;
    const cplx l = divide(below, m(k, k));
    for (Eigen::Index j = k + 1; j < n; ++j) m(k + 1, j) -= l * m(k, j);
    x(k + 1) -= l * x(k);
  }
  // Back substitution on the upper triangle.
  for (Eigen::Index k = n - 1; k >= 0; --k) {
    cplx s = x(k);
    for (Eigen::Index j = k + 1; j < n; ++j) s -= m(k, j) * x(j);
    x(k) = divide(s, m(k, k));
  }
}

Eigen::MatrixXcd FrequencyResponse::at_point(std::complex<double> p) const {
  Eigen::MatrixXcd g = D_.cast<std::complex<double>>();
  if (H_.rows() == 0) return g;
  Eigen::MatrixXcd work(H_.rows(), H_.cols());
  Eigen::VectorXcd x(H_.rows());
  for (Eigen::Index in = 0; in < B_.cols(); ++in) {
    x = B_.col(in).cast<std::complex<double>>();
    solve(p, work, x);
    g.col(in) += C_.cast<std::complex<double>>() * x;
  }
  return g;
}

Eigen::MatrixXcd FrequencyResponse::at(double omega) const {
  return at_point(point(omega));
}

std::complex<double> FrequencyResponse::siso_at(double omega, int out, int in) const {
  const std::complex<double> d = D_(out, in);
  if (H_.rows() == 0) return d;
  Eigen::MatrixXcd work(H_.rows(), H_.cols());
  Eigen::VectorXcd x = B_.col(in).cast<std::complex<double>>();
  solve(point(omega), work, x);
  return C_.row(out).transpose().cast<std::complex<double>>().cwiseProduct(x).sum() + d;
}

std::vector<std::complex<double>> FrequencyResponse::siso(std::span<const double> omegas, int out,
                                                          int in) const {
  if (out < 0 || out >= D_.rows() || in < 0 || in >= D_.cols()) {
    throw std::invalid_argument("frequency response: no channel (" + std::to_string(out) + ", " +
                                std::to_string(in) + ")");
  }
  std::vector<std::complex<double>> h;
  h.reserve(omegas.size());
  const std::complex<double> d = D_(out, in);
  if (H_.rows() == 0) {
    h.assign(omegas.size(), d);
    return h;
  }
  // Row vector C_out in complex form once; the work matrix is reused across frequencies.
  const Eigen::RowVectorXcd c = C_.row(out).cast<std::complex<double>>();
  const Eigen::VectorXcd b = B_.col(in).cast<std::complex<double>>();
  Eigen::MatrixXcd work(H_.rows(), H_.cols());
  Eigen::VectorXcd x(H_.rows());
  for (const double w : omegas) {
    x = b;
    solve(point(w), work, x);
    h.push_back(c.transpose().cwiseProduct(x).sum() + d);
  }
  return h;
}

std::vector<double> logspace(double w_min, double w_max, int points) {
  if (!std::isfinite(w_min) || w_min <= 0.0) {
    throw std::invalid_argument("w_min must be positive and finite");
  }
  if (!std::isfinite(w_max) || !(w_max > w_min)) {
    throw std::invalid_argument("w_max must be finite and greater than w_min");
  }
  if (points < 2) throw std::invalid_argument("points must be at least 2");
  std::vector<double> w(static_cast<std::size_t>(points));
  const double a = std::log10(w_min);
  const double b = std::log10(w_max);
  for (int i = 0; i < points; ++i) {
    w[static_cast<std::size_t>(i)] = std::pow(10.0, a + (b - a) * i / (points - 1));
  }
  w.back() = w_max;
  return w;
}

std::vector<double> magnitude_db(std::span<const std::complex<double>> h) {
  std::vector<double> m;
  m.reserve(h.size());
  for (const auto& x : h) m.push_back(20.0 * std::log10(std::abs(x)));
  return m;
}

std::vector<double> unwrapped_phase_deg(std::span<const std::complex<double>> h) {
  constexpr double kDeg = 180.0 / std::numbers::pi;
  std::vector<double> p;
  p.reserve(h.size());
  for (const auto& x : h) {
    const double a = std::arg(x) * kDeg;
    p.push_back(p.empty() ? a : a + 360.0 * std::round((p.back() - a) / 360.0));
  }
  return p;
}

}  // namespace jointrig::analysis
