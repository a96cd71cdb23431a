#include "rt_core/analysis/joint_loop.hpp"

#include <algorithm>
#include <stdexcept>

#include "rt_core/analysis/loop_cut.hpp"
#include "rt_core/core/check.hpp"
#include "rt_core/linear/closed_loop.hpp"

namespace jointrig::analysis {

double nominal_ke(const ControllerSpec& spec, const PlantParams& plant) {
  const auto it = spec.options.find("Ken_Nm_rad");
  return it != spec.options.end() ? it->second : plant.Ke_Nm_rad;
}

Diagram joint_loop(const ControllerSpec& spec, const PlantParams& plant, double period_s,
                   const JointLoopOptions& options) {
  require_non_negative("ke_ratio", options.ke_ratio);
  const Controller controller = make_controller(spec, plant, period_s);
  return joint_loop(controller.diagram(), plant, options.ke_ratio * nominal_ke(spec, plant),
                    options.model, options.delay_periods);
}

StateSpace response(const Diagram& loop, const std::string& input, const std::string& output,
                    double period_s) {
  const auto& in = loop.inputs();
  const auto it = std::find(in.begin(), in.end(), input);
  if (it == in.end()) {
    std::string known;
    for (const auto& x : in) known += (known.empty() ? "" : ", ") + x;
    throw std::invalid_argument("input: the loop has no input '" + input + "' (known: " + known +
                                ")");
  }
  bool defined = std::find(in.begin(), in.end(), output) != in.end();
  for (const auto& n : loop.nodes()) {
    defined = defined || std::find(n.outputs.begin(), n.outputs.end(), output) != n.outputs.end();
  }
  if (!defined) {
    throw std::invalid_argument(
        "output: the loop has no signal '" + output +
        "' (plant.<output of the plant model> or ctrl.<controller signal>)");
  }
  const StateSpace sys = loop.linear_model(period_s, {output});
  return sys.siso(sys.outputs() - 1, static_cast<int>(it - in.begin()));
}

Diagram joint_loop(const Diagram& controller, const PlantParams& plant, double Ke_Nm_rad,
                   const PlantModelOptions& model, int delay_periods) {
  PlantModelOptions m = model;
  m.Ke_Nm_rad = Ke_Nm_rad;
  const Diagram loop = close_loop(controller, two_inertia_model(plant, m), {}, delay_periods);
  return add_input(loop, "iq_ref_A", "tau_m_Nm", 1.0 / plant.Kt_Nm_A);
}

}  // namespace jointrig::analysis
