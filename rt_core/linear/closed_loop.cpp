#include "rt_core/linear/closed_loop.hpp"

#include <stdexcept>
#include <string>

#include "rt_core/controllers/controller.hpp"
#include "rt_core/linear/plant_model.hpp"

namespace jointrig {

Diagram close_loop(const Diagram& controller, const StateSpace& plant,
                   const std::vector<std::string>& outputs, int command_delay_periods) {
  if (command_delay_periods < 0) {
    throw std::invalid_argument("delay_periods: must not be negative (got " +
                                std::to_string(command_delay_periods) + ")");
  }
  Diagram d;
  d.input("ref");
  d.input("tau_ext_in_Nm");
  std::vector<std::string> plant_outputs;
  plant_outputs.reserve(kPlantOutputs.size());
  for (const auto name : kPlantOutputs) plant_outputs.push_back("plant." + std::string(name));
  d.block("plant", plant, {"iq_ref_A", "tau_ext_in_Nm"}, plant_outputs);
  std::map<std::string, std::string> bind{{"ref", "ref"}};
  for (const auto name : kControllerInputs) {
    if (name != "ref") bind[std::string(name)] = "plant." + std::string(name);
  }
  d.include(controller, "ctrl.", bind);
  if (command_delay_periods > 0) {
    d.delay("iq_ref_A", command_delay_periods, "ctrl.iq_ref_A");
  } else {
    d.gain("iq_ref_A", 1.0, "ctrl.iq_ref_A");
  }
  for (const auto& o : outputs) d.output(o);
  return d;
}

}  // namespace jointrig
