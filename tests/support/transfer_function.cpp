#include "tests/support/transfer_function.hpp"

#include <cmath>
#include <stdexcept>

namespace jointrig::test {

std::complex<double> polyval(const Poly& p, std::complex<double> s) {
  std::complex<double> y = 0.0;
  for (auto it = p.rbegin(); it != p.rend(); ++it) y = y * s + *it;
  return y;
}

Poly polymul(const Poly& a, const Poly& b) {
  Poly c(a.size() + b.size() - 1, 0.0);
  for (std::size_t i = 0; i < a.size(); ++i) {
    for (std::size_t j = 0; j < b.size(); ++j) c[i + j] += a[i] * b[j];
  }
  return c;
}

Poly poly_from_poles(const std::vector<double>& poles) {
  Poly p{1.0};
  for (const double q : poles) p = polymul(p, {q, 1.0});
  return p;
}

StateSpace realize(const TransferFunction& tf) {
  Poly den = tf.den;
  Poly num = tf.num;
  while (!den.empty() && den.back() == 0.0) den.pop_back();
  const int n = static_cast<int>(den.size()) - 1;
  if (n < 1 || num.size() > den.size()) throw std::invalid_argument("realize: improper tf");
  num.resize(den.size(), 0.0);
  const double lead = den.back();
  const double w0 = den[0] != 0.0 ? std::pow(std::abs(den[0] / lead), 1.0 / n) : 1.0;
  // In s' = s / w0: den'(s') = sum den_i w0^i s'^i / (lead w0^n), likewise num.
  Poly a(den.size()), b(num.size());
  for (int i = 0; i <= n; ++i) {
    const double scale = std::pow(w0, i - n) / lead;
    a[i] = den[i] * scale;
    b[i] = num[i] * scale;
  }
  // x' = w0 (Ac x + Bc u), y = C x + D u with the companion form of den'.
  Eigen::MatrixXd A = Eigen::MatrixXd::Zero(n, n);
  for (int i = 0; i + 1 < n; ++i) A(i, i + 1) = 1.0;
  for (int i = 0; i < n; ++i) A(n - 1, i) = -a[i];
  Eigen::MatrixXd B = Eigen::MatrixXd::Zero(n, 1);
  B(n - 1, 0) = 1.0;
  const double d = b[n];
  Eigen::MatrixXd C(1, n);
  for (int i = 0; i < n; ++i) C(0, i) = b[i] - d * a[i];
  return {w0 * A, w0 * B, C, Eigen::MatrixXd::Constant(1, 1, d)};
}

std::vector<double> step_response(const TransferFunction& tf, double period_s, int samples,
                                  double amplitude) {
  const StateSpace sys = discretize_zoh(realize(tf), period_s);
  Eigen::VectorXd x = Eigen::VectorXd::Zero(sys.states());
  std::vector<double> y;
  y.reserve(static_cast<std::size_t>(samples));
  for (int k = 0; k < samples; ++k) {
    y.push_back((sys.C * x)(0) + sys.D(0, 0) * amplitude);
    x = sys.A * x + sys.B.col(0) * amplitude;
  }
  return y;
}

std::vector<double> logspace(double from, double to, int count) {
  std::vector<double> w;
  const double a = std::log10(from);
  const double b = std::log10(to);
  for (int i = 0; i < count; ++i) w.push_back(std::pow(10.0, a + (b - a) * i / (count - 1)));
  return w;
}

}  // namespace jointrig::test
