#pragma once
// The controller compositions, one file each; controller.cpp keeps the registry of names.
// Every builder validates its options with OptionReader, designs the gains and wires the blocks.

#include "rt_core/controller.hpp"

namespace jointrig {

struct BuiltController {
  Diagram diagram;
  Design design;
};

/// `none`: no control, i_q^ref = ref [A] (open-loop current command, e.g. for identification).
BuiltController build_none(const ControllerSpec& spec, const PlantParams& plant);
/// `dob`: DOB-based motor acceleration control, Fig. 2.6; ref = a_m^ref [rad/s^2].
BuiltController build_dob(const ControllerSpec& spec, const PlantParams& plant);

}  // namespace jointrig
