#include "rt_core/linear/state_space.hpp"

#include <stdexcept>
#include <unsupported/Eigen/MatrixFunctions>

namespace jointrig {

StateSpace::StateSpace(Eigen::MatrixXd a, Eigen::MatrixXd b, Eigen::MatrixXd c, Eigen::MatrixXd d,
                       double period)
    : A(std::move(a)), B(std::move(b)), C(std::move(c)), D(std::move(d)), period_s(period) {}

StateSpace StateSpace::gain(Eigen::MatrixXd d, double period) {
  const auto ny = d.rows();
  const auto nu = d.cols();
  return {Eigen::MatrixXd(0, 0), Eigen::MatrixXd(0, nu), Eigen::MatrixXd(ny, 0), std::move(d),
          period};
}

void StateSpace::validate(const std::string& what) const {
  auto fail = [&](const std::string& why) { throw std::invalid_argument(what + ": " + why); };
  const auto n = A.rows();
  if (A.cols() != n) fail("A is " + std::to_string(n) + "x" + std::to_string(A.cols()));
  if (B.rows() != n)
    fail("B has " + std::to_string(B.rows()) + " rows, A has " + std::to_string(n));
  if (C.cols() != n)
    fail("C has " + std::to_string(C.cols()) + " columns, A has " + std::to_string(n));
  if (D.rows() != C.rows() || D.cols() != B.cols()) {
    fail("D is " + std::to_string(D.rows()) + "x" + std::to_string(D.cols()) + ", expected " +
         std::to_string(C.rows()) + "x" + std::to_string(B.cols()));
  }
  if (!A.allFinite() || !B.allFinite() || !C.allFinite() || !D.allFinite())
    fail("non-finite entry");
  if (!(period_s >= 0.0) || !std::isfinite(period_s)) fail("sample period must be >= 0");
}

Eigen::MatrixXcd StateSpace::evaluate(std::complex<double> s) const {
  const auto n = A.rows();
  if (n == 0) return D.cast<std::complex<double>>();
  Eigen::MatrixXcd m = -A.cast<std::complex<double>>();
  m.diagonal().array() += s;
  const Eigen::MatrixXcd x = m.partialPivLu().solve(B.cast<std::complex<double>>());
  return C.cast<std::complex<double>>() * x + D.cast<std::complex<double>>();
}

Eigen::MatrixXcd StateSpace::frequency_response(double omega) const {
  const std::complex<double> jw(0.0, omega);
  return evaluate(is_discrete() ? std::exp(jw * period_s) : jw);
}

Eigen::VectorXcd StateSpace::poles() const {
  if (A.rows() == 0) return {};
  return Eigen::EigenSolver<Eigen::MatrixXd>(A, false).eigenvalues();
}

bool StateSpace::is_stable() const {
  const Eigen::VectorXcd p = poles();
  for (const auto& z : p) {
    if (is_discrete() ? std::abs(z) >= 1.0 : z.real() >= 0.0) return false;
  }
  return true;
}

StateSpace StateSpace::siso(int out, int in) const {
  return {A, B.col(in), C.row(out), D.block(out, in, 1, 1), period_s};
}

StateSpace discretize_zoh(const StateSpace& c, double period_s) {
  c.validate("discretize_zoh input");
  if (c.is_discrete()) throw std::invalid_argument("discretize_zoh: system is already discrete");
  if (!(period_s > 0.0) || !std::isfinite(period_s)) {
    throw std::invalid_argument("discretize_zoh: period_s must be positive and finite");
  }
  const auto n = c.states();
  const auto m = c.inputs();
  if (n == 0) return StateSpace(c.A, c.B, c.C, c.D, period_s);
  Eigen::MatrixXd aug = Eigen::MatrixXd::Zero(n + m, n + m);
  aug.topLeftCorner(n, n) = c.A * period_s;
  aug.topRightCorner(n, m) = c.B * period_s;
  const Eigen::MatrixXd e = aug.exp();
  return {e.topLeftCorner(n, n), e.topRightCorner(n, m), c.C, c.D, period_s};
}

}  // namespace jointrig
