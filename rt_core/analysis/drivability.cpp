#include "rt_core/analysis/drivability.hpp"

#include <algorithm>
#include <stdexcept>

namespace jointrig::analysis {

namespace {

int input_index(const Diagram& d, const std::string& name) {
  const auto& in = d.inputs();
  const auto it = std::find(in.begin(), in.end(), name);
  if (it == in.end()) {
    throw std::invalid_argument("drivability: the loop has no input '" + name +
                                "' (build it with joint_loop())");
  }
  return static_cast<int>(it - in.begin());
}

}  // namespace

DrivabilityMatrix drivability_matrix(const Diagram& loop, double period_s) {
  const int ext = input_index(loop, "tau_ext_in_Nm");
  const int tm = input_index(loop, "tau_m_Nm");
  const StateSpace sys = loop.linear_model(period_s, {"plant.a_l_true_rad_s2", "plant.a_m_rad_s2"});
  const int al = sys.outputs() - 2;
  const int am = sys.outputs() - 1;
  return {sys.siso(al, ext), sys.siso(am, ext), sys.siso(al, tm), sys.siso(am, tm)};
}

IdealDrivability ideal_drivability(const PlantParams& p) {
  p.validate();
  return {-1.0 / p.Jl_kgm2, -p.Rg / p.Jl_kgm2, 1.0 / (p.Jm_kgm2 * p.Rg), 1.0 / p.Jm_kgm2};
}

}  // namespace jointrig::analysis
