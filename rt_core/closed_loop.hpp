#pragma once
// A controller diagram closed around a plant model, as one Diagram: the form in which the
// analysis (rt_core/analysis) and the closed-loop tests use the controllers that the tick runs.
//
// External inputs: "ref" (the controller's reference) and "tau_ext_in_Nm" (external torque on the
// load besides the environment). Every plant output is a signal named "plant.<name>" (see
// kPlantOutputs), every controller signal "ctrl.<name>"; "iq_ref_A" is the controller output.

#include "rt_core/diagram.hpp"
#include "rt_core/state_space.hpp"

namespace jointrig {

/// Closes `controller` (a controller diagram, see controller.hpp) around `plant` (inputs and
/// outputs as kPlantInputs and kPlantOutputs). `outputs` become the diagram's outputs.
Diagram close_loop(const Diagram& controller, const StateSpace& plant,
                   const std::vector<std::string>& outputs);

}  // namespace jointrig
