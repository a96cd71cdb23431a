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

/// `errc_ltc`: load-side torque control on the ERRC, Fig. 4.12; ref = tau_l^cmd [N m].
BuiltController build_errc_ltc(const ControllerSpec& spec, const PlantParams& plant);
/// `force_impulse`: force impulse control, Fig. 5.3; ref = P^cmd [N m s].
BuiltController build_force_impulse(const ControllerSpec& spec, const PlantParams& plant);
/// `force_impulse_ltc`: torque control by force impulse control, Fig. 5.5; ref = tau^cmd [N m].
BuiltController build_force_impulse_ltc(const ControllerSpec& spec, const PlantParams& plant);
/// `velocity_pi`: motor-side PI velocity control with FPIDO, Fig. 4.8; ref = omega_m^ref [rad/s].
BuiltController build_velocity_pi(const ControllerSpec& spec, const PlantParams& plant);

}  // namespace jointrig
