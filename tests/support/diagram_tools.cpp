#include "tests/support/diagram_tools.hpp"

#include <algorithm>
#include <stdexcept>

#include "rt_core/linear/plant_model.hpp"

namespace jointrig::test {

Diagram plant_diagram(const StateSpace& plant, const std::vector<std::string>& inputs) {
  Diagram d;
  for (const auto& name : inputs) d.input(name);
  std::vector<std::string> outs;
  outs.reserve(kPlantOutputs.size());
  for (const auto n : kPlantOutputs) outs.emplace_back(n);
  d.block("plant", plant, {"iq_ref_A", "tau_ext_in_Nm"}, outs);
  return d;
}

Diagram cut_at(const Diagram& d, const std::string& signal) {
  Diagram cut;
  for (const auto& name : d.inputs()) cut.input(name);
  cut.input(signal);
  int dropped = 0;
  for (const auto& node : d.nodes()) {
    if (std::find(node.outputs.begin(), node.outputs.end(), signal) != node.outputs.end()) {
      if (node.outputs.size() != 1) throw std::invalid_argument("cut_at: multi-output node");
      ++dropped;
      continue;
    }
    cut.node(node, node.inputs, node.outputs);
  }
  if (dropped != 1) throw std::invalid_argument("cut_at: no node defines '" + signal + "'");
  for (const auto& name : d.outputs()) cut.output(name);
  return cut;
}

}  // namespace jointrig::test
