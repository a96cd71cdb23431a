#pragma once
// Diagram helpers for the tests.
//  - plant_diagram(): the linear plant as a Diagram block fed by the signals "iq_ref_A" and
//    "tau_ext_in_Nm", its outputs named as kPlantOutputs, with `inputs` declared as the diagram's
//    external inputs (by default those two), for wiring blocks to the joint.
//  - cut_at(): opens a loop at one signal: the node that defines `signal` is dropped and `signal`
//    becomes one more external input (the last). Used to check the "loop_feedback" convention of
//    rt_core/controllers/controllers.hpp: with the loop cut there, the transfer from "ref" to the
//    regulated quantity is the dissertation's open loop G_op.

#include <string>
#include <vector>

#include "rt_core/linear/diagram.hpp"
#include "rt_core/linear/state_space.hpp"

namespace jointrig::test {

Diagram plant_diagram(const StateSpace& plant,
                      const std::vector<std::string>& inputs = {"iq_ref_A", "tau_ext_in_Nm"});

Diagram cut_at(const Diagram& d, const std::string& signal);

}  // namespace jointrig::test
