#pragma once
// A controller is a composition of blocks, written as one Diagram (see diagram.hpp) with the
// inputs of kControllerInputs and the single output "iq_ref_A". It is built outside the tick from
// a ControllerSpec, the nominal plant parameters and Ts; step() is noexcept and allocation-free.
// Controllers do not use the measured current: each feeds its own i_q^ref back to its observers,
// which is the current the drive is commanded to hold over the coming period.
//
// Saturation. The diagram is linear; the tick limits its output u after it (CommandLimit). The
// three-argument step() applies the limit itself and feeds the applied command back, so that the
// controller's states follow what the drive was actually told:
//  - observers (DOB, MNC, FPIDO: the blocks that read "iq_ref_A", see Diagram::applied_command)
//    see the applied current. In the compiled state space (diagram.hpp) the next state is linear
//    in what they read, so the correction is x[k+1] += s_obs e, e = applied - (u + offset_A), with
//    s_obs the states' sensitivity to that signal, computed once at build time from the same
//    diagram with those reads cut (DiagramRuntime::feed_back). Observers that do not read the
//    command (LTOB, VDO, LVOB) need nothing.
//  - integrators that act on the command (the PI velocity loop, the I-P and PID TTCs, the RRC
//    loop's torque integral) get back-calculation anti-windup, x' += column * e
//    (Diagram::back_calculation; each block's model says which column and why): a term linear
//    in e, so it joins s_obs in the same precomputed column. The outer loops of errc_ltc and
//    force_impulse(_ltc), which command omega_m^ref (the ERRC's torque integral, P^cmd - P_s),
//    are not tracked: their inner PI is, which is enough for a limit that lets the loop move
//    (controller_saturation_test: errc_ltc), but a limit held long against them still winds them
//    up.
// Unlimited (e == 0) the state is bit for bit that of the two-argument step(), which is the
// linear diagram that the analysis sees. offset_A (identification excitation) is added to u before
// the limit and is not fed back: as before the limit existed, the observers take it as a
// disturbance; only what the limit removes is fed back. A tick costs one comparison more when
// unlimited, and nx multiply-adds when limited; it stays noexcept and allocation-free.

#include <array>
#include <limits>
#include <map>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "rt_core/core/plant_params.hpp"
#include "rt_core/core/types.hpp"
#include "rt_core/linear/diagram.hpp"

namespace jointrig {

/// Inputs of every controller diagram, in this order. "ref" is the controller's reference; its
/// meaning and unit depend on the controller (Design::reference says which).
inline constexpr std::array<std::string_view, 7> kControllerInputs = {
    "theta_m_rad", "omega_m_rad_s", "iq_A", "tau_s_Nm", "a_l_rad_s2", "theta_l_rad", "ref"};
inline constexpr std::string_view kControllerOutput = "iq_ref_A";

/// What a user asks for: a controller type and its design options (SI, named with units).
struct ControllerSpec {
  std::string type;                       ///< one of controller_types()
  std::map<std::string, double> options;  ///< e.g. {"g_dm_rad_s", 628}; unknown keys are errors
  std::vector<double> poles_rad_s;        ///< pole placement where the design uses it
};

/// Designed gains and derived quantities, as `jointrig design` prints them.
struct Design {
  std::string controller;
  std::string reference;                              ///< what the "ref" input means, with its unit
  std::vector<std::pair<std::string, double>> gains;  ///< SI values, in design order
  std::vector<std::pair<std::string, double>> frequencies;  ///< derived [rad/s] or ratios [-]

  [[nodiscard]] double gain(const std::string& name) const;  ///< throws if absent
};

/// The command limit the tick applies after the controller:
/// i_q = clamp(u + offset_A, -max_abs_A, max_abs_A).
struct CommandLimit {
  double offset_A = 0.0;  ///< added to the controller's output before the limit (excitation) [A]
  double max_abs_A = std::numeric_limits<double>::infinity();  ///< |i_q^ref| limit [A], >= 0
};

class Controller {
 public:
  Controller(Diagram diagram, double period_s, Design design);

  /// One tick, unlimited: the current reference i_q^ref [A] for these sensors and this reference.
  double step(const Sensors& s, double reference) noexcept;
  /// One tick with saturation: returns the applied command clamp(u + offset_A, +-max_abs_A), where
  /// u is the controller's own output; the observers see the applied current, the integrators do
  /// not wind up (see the top of this file). Not limited, it returns u + offset_A of the
  /// two-argument step() bit for bit and leaves the same state. A non-finite u + offset_A is
  /// returned as it is (nothing fed back), for the supervisor to trip on. signal() reports the
  /// diagram's signals of this tick as computed (e.g. "iq_ref_A" is u, not the applied value).
  double step(const Sensors& s, double reference, const CommandLimit& limit) noexcept;
  void reset() noexcept { runtime_.reset(); }

  /// Any internal signal of the diagram after the last step (e.g. an observer's estimate).
  [[nodiscard]] double signal(int index) const noexcept { return runtime_.signal(index); }
  [[nodiscard]] int signal_index(const std::string& name) const {
    return runtime_.signal_index(name);
  }
  [[nodiscard]] const Diagram& diagram() const { return diagram_; }
  [[nodiscard]] const Design& design() const { return design_; }
  [[nodiscard]] double period_s() const { return runtime_.period_s(); }

 private:
  Diagram diagram_;
  DiagramRuntime runtime_;
  Design design_;
};

/// Reads a spec's options and poles, remembering what was used, so that finish() can reject the
/// rest: an unknown option, or a poles list given to a controller that places no poles.
class OptionReader {
 public:
  explicit OptionReader(const ControllerSpec& spec) : spec_(spec) {}
  /// A positive, finite option, or `fallback` when absent.
  double positive(const std::string& key, double fallback);
  /// The spec's poles [rad/s], or `fallback` when none are given; marks the poles as used (the
  /// pole-placement design validates count and values).
  std::vector<double> poles(std::vector<double> fallback);
  /// Throws std::invalid_argument naming the first option no one asked for
  /// ("controller.options.<key>: ...") or, if poles were given but never read,
  /// "controller.poles_rad_s: <type> places no poles".
  void finish() const;

 private:
  const ControllerSpec& spec_;
  std::vector<std::string> used_;
  bool poles_used_ = false;
};

/// A diagram with every controller input declared and "iq_ref_A" as its output.
Diagram controller_skeleton();

/// Names accepted as ControllerSpec::type.
std::vector<std::string> controller_types();

/// Gain design only (no blocks built). Throws std::invalid_argument naming the bad field.
Design design_controller(const ControllerSpec& spec, const PlantParams& plant);

/// Designs the gains and builds the controller at period_s [s]. Throws std::invalid_argument.
Controller make_controller(const ControllerSpec& spec, const PlantParams& plant, double period_s);

}  // namespace jointrig
