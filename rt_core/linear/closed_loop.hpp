#pragma once
// A controller diagram closed around a plant model, as one Diagram: the form in which the
// analysis (rt_core/analysis) and the closed-loop tests use the controllers that the tick runs.
//
// External inputs: "ref" (the controller's reference) and "tau_ext_in_Nm" (external torque on the
// load besides the environment). Every plant output is a signal named "plant.<name>" (see
// kPlantOutputs), every controller signal "ctrl.<name>"; "iq_ref_A" is the plant's current
// reference: the controller's output ctrl.iq_ref_A, or that output delayed by the rig's command
// delay (z^-N: a drive that applies its target at the next SYNC adds N = 1). The controller's
// observers still read its own, undelayed command (what it knows it sent).

#include "rt_core/linear/diagram.hpp"
#include "rt_core/linear/state_space.hpp"

namespace jointrig {

/// Closes `controller` (a controller diagram, see controller.hpp) around `plant` (inputs and
/// outputs as kPlantInputs and kPlantOutputs). `outputs` become the diagram's outputs.
/// command_delay_periods > 0 puts z^-N between the controller and the plant; such a loop has
/// only a discrete model (Diagram::linear_model(period_s > 0)). Throws std::invalid_argument
/// for a negative delay.
Diagram close_loop(const Diagram& controller, const StateSpace& plant,
                   const std::vector<std::string>& outputs, int command_delay_periods = 0);

}  // namespace jointrig
