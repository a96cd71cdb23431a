#include "rt_core/analysis/frequency_response.hpp"

#include <cmath>
#include <stdexcept>
#include <string>

namespace jointrig::analysis {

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
  const Eigen::Index n = H_.rows();
  m = -H_.cast<std::complex<double>>();
  m.diagonal().array() += p;
  // Forward elimination of the single sub-diagonal; rows k and k+1 both start at column k.
  for (Eigen::Index k = 0; k + 1 < n; ++k) {
    if (std::abs(m(k + 1, k)) > std::abs(m(k, k))) {
      m.row(k).tail(n - k).swap(m.row(k + 1).tail(n - k));
      std::swap(x(k), x(k + 1));
    }
    if (m(k + 1, k) == 0.0) continue;
    const std::complex<double> l = m(k + 1, k) / m(k, k);
    m.row(k + 1).tail(n - k - 1) -= l * m.row(k).tail(n - k - 1);
    m(k + 1, k) = 0.0;
    x(k + 1) -= l * x(k);
  }
  // Back substitution on the upper triangle.
  for (Eigen::Index k = n - 1; k >= 0; --k) {
    std::complex<double> s = x(k);
    for (Eigen::Index j = k + 1; j < n; ++j) s -= m(k, j) * x(j);
    x(k) = s / m(k, k);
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
  return C_.row(out).cast<std::complex<double>>().dot(x) + d;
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
    h.push_back((c * x)(0) + d);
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

}  // namespace jointrig::analysis
