#include "tests/support/closed_loop_sim.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace jointrig::test {

std::vector<double> LoopTrace::channel(std::string_view name) const {
  const auto it = std::find(kPlantOutputs.begin(), kPlantOutputs.end(), name);
  if (it == kPlantOutputs.end())
    throw std::invalid_argument("no plant output " + std::string(name));
  const auto i = static_cast<std::size_t>(it - kPlantOutputs.begin());
  std::vector<double> out;
  out.reserve(y.size());
  for (const auto& row : y) out.push_back(row[i]);
  return out;
}

LoopTrace simulate_loop(Controller& controller, const StateSpace& continuous_plant,
                        const std::function<double(double)>& ref,
                        const std::function<double(double)>& tau_ext, int samples) {
  const double ts = controller.period_s();
  const StateSpace plant = discretize_zoh(continuous_plant, ts);
  Eigen::VectorXd x = Eigen::VectorXd::Zero(plant.states());
  LoopTrace trace;
  for (int k = 0; k < samples; ++k) {
    const double t = k * ts;
    const double te = tau_ext(t);
    // Sensors at the sampling instant: the current reference of this tick is not known yet, so
    // only the external torque's feedthrough enters (controllers never read iq_A).
    const Eigen::VectorXd y = plant.C * x + plant.D.col(1) * te;
    Sensors s;
    s.theta_m_rad = y(0);
    s.omega_m_rad_s = y(1);
    s.iq_A = y(2);
    s.tau_s_Nm = y(3);
    s.a_l_rad_s2 = y(4);
    s.theta_l_rad = y(5);
    s.omega_l_rad_s = y(6);
    const double iq_ref = controller.step(s, ref(t));
    Eigen::Vector2d u(iq_ref, te);
    x = plant.A * x + plant.B * u;
    trace.t_s.push_back(t);
    std::array<double, kPlantOutputs.size()> row{};
    for (std::size_t i = 0; i < row.size(); ++i) row[i] = y(static_cast<Eigen::Index>(i));
    trace.y.push_back(row);
    trace.iq_ref_A.push_back(iq_ref);
  }
  return trace;
}

double nrmse(const std::vector<double>& a, const std::vector<double>& b) {
  if (a.size() != b.size() || b.empty()) throw std::invalid_argument("nrmse: size mismatch");
  double se = 0.0;
  for (std::size_t i = 0; i < a.size(); ++i) se += (a[i] - b[i]) * (a[i] - b[i]);
  const auto [lo, hi] = std::minmax_element(b.begin(), b.end());
  return std::sqrt(se / static_cast<double>(a.size())) / (*hi - *lo);
}

}  // namespace jointrig::test
