#include "rt_core/controllers/controller.hpp"

#include <algorithm>
#include <cmath>
#include <functional>
#include <stdexcept>

#include "rt_core/controllers/controllers.hpp"
#include "rt_core/core/field_error.hpp"

namespace jointrig {

namespace {

using Builder = std::function<BuiltController(const ControllerSpec&, const PlantParams&)>;

const std::vector<std::pair<std::string, Builder>>& registry() {
  static const std::vector<std::pair<std::string, Builder>> table = {
      {"none", build_none},
      {"dob", build_dob},
      {"ltc_dob", build_ltc_dob},
      {"rrc_ltc", build_rrc_ltc},
      {"ttc_mnc", build_ttc_mnc},
      {"ttc_pid", build_ttc_pid},
      {"errc_ltc", build_errc_ltc},
      {"force_impulse", build_force_impulse},
      {"force_impulse_ltc", build_force_impulse_ltc},
      {"velocity_pi", build_velocity_pi},
  };
  return table;
}

BuiltController build(const ControllerSpec& spec, const PlantParams& plant) {
  plant.validate();
  for (const auto& [name, builder] : registry()) {
    if (name == spec.type) return builder(spec, plant);
  }
  std::string known;
  for (const auto& [name, builder] : registry()) known += (known.empty() ? "" : ", ") + name;
  throw FieldError("controller.type", "controller.type: unknown controller '" + spec.type +
                                          "' (known: " + known + ")");
}

}  // namespace

double Design::gain(const std::string& name) const {
  for (const auto& [k, v] : gains) {
    if (k == name) return v;
  }
  throw std::invalid_argument("design of " + controller + " has no gain '" + name + "'");
}

Controller::Controller(Diagram diagram, double period_s, Design design)
    : diagram_(std::move(diagram)), runtime_(diagram_, period_s), design_(std::move(design)) {
  if (runtime_.input_count() != kControllerInputs.size() || runtime_.output_count() != 1) {
    throw std::invalid_argument("controller " + design_.controller +
                                ": diagram must have the controller inputs and one output");
  }
}

double Controller::step(const Sensors& s, double reference) noexcept {
  const std::array<double, kControllerInputs.size()> in = {
      s.theta_m_rad, s.omega_m_rad_s, s.iq_A, s.tau_s_Nm, s.a_l_rad_s2, s.theta_l_rad, reference};
  double iq_ref = 0.0;
  runtime_.step(in, {&iq_ref, 1});
  return iq_ref;
}

double Controller::step(const Sensors& s, double reference, const CommandLimit& limit) noexcept {
  const double commanded = step(s, reference) + limit.offset_A;
  if (!std::isfinite(commanded)) return commanded;
  // min/max rather than std::clamp: defined for any limit, and exact when nothing is limited.
  const double applied = std::min(std::max(commanded, -limit.max_abs_A), limit.max_abs_A);
  runtime_.feed_back(applied - commanded);
  return applied;
}

double OptionReader::positive(const std::string& key, double fallback) {
  used_.push_back(key);
  const auto it = spec_.options.find(key);
  if (it == spec_.options.end()) return fallback;
  if (!std::isfinite(it->second) || it->second <= 0.0) {
    throw FieldError("controller.options." + key,
                     "controller.options." + key + " must be positive and finite");
  }
  return it->second;
}

std::vector<double> OptionReader::poles(std::vector<double> fallback) {
  poles_used_ = true;
  if (spec_.poles_rad_s.empty()) return fallback;
  return spec_.poles_rad_s;
}

void OptionReader::finish() const {
  for (const auto& [key, value] : spec_.options) {
    if (std::find(used_.begin(), used_.end(), key) == used_.end()) {
      std::string known;
      for (const auto& u : used_) known += (known.empty() ? "" : ", ") + u;
      throw FieldError("controller.options." + key,
                       "controller.options." + key + ": unknown option for " + spec_.type +
                           " (known: " + (known.empty() ? "none" : known) + ")");
    }
  }
  if (!poles_used_ && !spec_.poles_rad_s.empty()) {
    throw FieldError("controller.poles_rad_s",
                     "controller.poles_rad_s: " + spec_.type + " places no poles");
  }
}

Diagram controller_skeleton() {
  Diagram d;
  for (const auto name : kControllerInputs) d.input(std::string(name));
  d.output(std::string(kControllerOutput));
  d.applied_command(std::string(kControllerOutput));  // observers reading it see the limit
  return d;
}

std::vector<std::string> controller_types() {
  std::vector<std::string> names;
  for (const auto& [name, builder] : registry()) names.push_back(name);
  return names;
}

Design design_controller(const ControllerSpec& spec, const PlantParams& plant) {
  return build(spec, plant).design;
}

Controller make_controller(const ControllerSpec& spec, const PlantParams& plant, double period_s) {
  auto built = build(spec, plant);
  return {std::move(built.diagram), period_s, std::move(built.design)};
}

}  // namespace jointrig
