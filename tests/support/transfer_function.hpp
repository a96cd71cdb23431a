#pragma once
// Closed forms for the tests, built from printed coefficient formulas and nothing else: a
// rational transfer function num(s)/den(s), its frequency response, an exact state-space
// realisation and its exact step response at the samples (ZOH of a step is exact). Independent
// of the controller diagrams that the tests hold to them.

#include <complex>
#include <vector>

#include "rt_core/linear/state_space.hpp"

namespace jointrig::test {

/// Coefficients in ascending powers of s: {c0, c1, ..., cn} is c0 + c1 s + ... + cn s^n.
using Poly = std::vector<double>;

std::complex<double> polyval(const Poly& p, std::complex<double> s);
Poly polymul(const Poly& a, const Poly& b);
/// prod_i (s + p_i)
Poly poly_from_poles(const std::vector<double>& poles);

struct TransferFunction {
  Poly num;
  Poly den;
  [[nodiscard]] std::complex<double> at(std::complex<double> s) const {
    return polyval(num, s) / polyval(den, s);
  }
  [[nodiscard]] std::complex<double> at_omega(double omega_rad_s) const {
    return at({0.0, omega_rad_s});
  }
};

/// Controllable canonical realisation of a proper tf, with the time axis scaled by
/// omega0 = |den_0 / den_n|^(1/n) so that the companion matrix is well conditioned.
StateSpace realize(const TransferFunction& tf);

/// y(k Ts) for k = 0..samples-1, for the input u(t) = amplitude for t >= 0 (exact).
std::vector<double> step_response(const TransferFunction& tf, double period_s, int samples,
                                  double amplitude = 1.0);

/// Logarithmically spaced frequencies [rad/s].
std::vector<double> logspace(double from, double to, int count);

}  // namespace jointrig::test
