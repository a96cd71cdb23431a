#pragma once
// The closed loop that every analysis starts from: a controller, designed for the nominal
// parameters of a profile, closed around the linear two-inertia plant
// (rt_core/linear/plant_model.hpp) whose environment stiffness is K_e = ke_ratio * K_en. The
// controller's diagram is the one its tick runs (close_loop()), so the analysis sees exactly the
// implemented structure.
//
// External inputs, in this order:
//   "ref"            the controller's reference (its meaning: Design::reference);
//   "tau_ext_in_Nm"  external torque on the load besides the environment; with K_e = 0 this is
//                    the tau_l^ext of the drivability matrix (2.7) (sign: rt_core/core/types.hpp);
//   "tau_m_Nm"       a motor torque tau_m acting on the rotor in addition to the controller's:
//                    injected at the plant's current input as tau_m / K_t, after the controller,
//                    so the controller does not see it (controllers feed back their own i_q^ref,
//                    so to them it is a motor-side disturbance, as in Fig. 2.4).
// Signals: "plant.<name>" for kPlantOutputs, "ctrl.<name>" for the controller's signals.

#include <string>

#include "rt_core/controllers/controller.hpp"
#include "rt_core/linear/plant_model.hpp"

namespace jointrig::analysis {

inline constexpr const char* kLoopFeedback = "ctrl.loop_feedback";

struct JointLoopOptions {
  double ke_ratio = 1.0;  ///< K_e / K_en of the true environment; 0 for a free load
  /// Plant model options besides K_e (sensor lags, current loop, damping); its Ke_Nm_rad is
  /// ignored and replaced by ke_ratio * K_en.
  PlantModelOptions model;
  /// The rig's command delay N in control periods (transport and computation: the command of
  /// tick k reaches the plant at tick k + N), z^-N between ctrl.iq_ref_A and the plant
  /// (closed_loop.hpp). N > 0 has only a discrete model.
  int delay_periods = 0;
};

/// K_en the controller is designed for: the spec's option "Ken_Nm_rad" where given, else the
/// profile's nominal plant.Ke_Nm_rad.
double nominal_ke(const ControllerSpec& spec, const PlantParams& plant);

/// The closed loop of `spec` (designed for `plant` with the controller period period_s) around
/// the linear plant with K_e = options.ke_ratio * K_en. Throws std::invalid_argument naming the
/// bad field (ke_ratio, controller options).
Diagram joint_loop(const ControllerSpec& spec, const PlantParams& plant, double period_s,
                   const JointLoopOptions& options);

/// The closed-loop response from the external input `input` (one of loop.inputs(), e.g. "ref",
/// "tau_ext_in_Nm", "tau_m_Nm") to any signal `output` of the loop (e.g. "plant.tau_s_true_Nm",
/// "ctrl.omega_l_hat_rad_s"), continuous if period_s == 0, else ZOH-discretised at period_s:
/// the command responses of (2.33), (3.12), (4.16), (5.8) and the drivability functions are
/// such responses. Throws std::invalid_argument "input: ..." or "output: ..." for a name the
/// loop does not have.
StateSpace response(const Diagram& loop, const std::string& input, const std::string& output,
                    double period_s = 0.0);

/// The same for a controller diagram built elsewhere, around the plant with K_e = Ke_Nm_rad
/// (model.Ke_Nm_rad is ignored), with the command delay of delay_periods periods.
Diagram joint_loop(const Diagram& controller, const PlantParams& plant, double Ke_Nm_rad,
                   const PlantModelOptions& model = {}, int delay_periods = 0);

}  // namespace jointrig::analysis
