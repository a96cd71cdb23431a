#include "rigs/profile/profile.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <limits>
#include <sstream>
#include <string_view>

#include "rigs/builtin_profiles.hpp"
#include "rigs/profile/toml_reader.hpp"

namespace jointrig {

namespace {

// [sim]: every key of sim_fields() may appear; the TomlReader's finish() rejects any other.
void read_sim(TomlReader& r, RigProfile& p) {
  p.sim = SimConfig::nominal(p.plant);
  p.has_sim = r.has("sim");
  if (!p.has_sim) return;
  p.sim.ideal = false;
  for (const auto& f : sim_fields()) {
    const std::string key = "sim." + std::string(f.key);
    if (!r.has(key)) continue;
    try {
      switch (f.kind) {
        case SimField::Kind::boolean:
          set_sim_bool(p.sim, f.key, r.boolean_or(key, false), "sim.");
          break;
        case SimField::Kind::name:
          set_sim_string(p.sim, f.key, r.string(key), "sim.");
          break;
        default:
          set_sim_number(p.sim, f.key, r.finite(key), "sim.");
          break;
      }
    } catch (const ProfileError&) {
      throw;
    } catch (const std::invalid_argument& e) {
      throw ProfileError(p.source + ": " + e.what());
    }
  }
  try {
    p.sim.validate();
  } catch (const std::invalid_argument& e) {
    throw ProfileError(p.source + ": " + e.what());
  }
}

// [design]: `controllers` (an array of controller names), and one table per controller with
// its options (numbers) and poles_rad_s (an array of numbers). Each table is checked by
// designing and building its controller at the profile's period.
void read_design(TomlReader& r, const toml::table& root, RigProfile& p) {
  if (!r.has("design")) return;
  r.allow_table("design");
  const auto* design = root.get("design")->as_table();
  if (design == nullptr) r.fail("design", "must be a table");
  const std::vector<std::string> known = controller_types();
  const auto is_known = [&](const std::string& c) {
    return std::find(known.begin(), known.end(), c) != known.end();
  };
  std::string known_list;
  for (const auto& c : known) known_list += (known_list.empty() ? "" : ", ") + c;
  const auto numbers = [&](const toml::node& node, const std::string& key) {
    const auto* a = node.as_array();
    if (a == nullptr) r.fail(key, "must be an array of numbers");
    std::vector<double> out;
    for (const auto& x : *a) {
      const auto v = x.value<double>();
      if (!x.is_number() || !v || !std::isfinite(*v)) r.fail(key, "must be an array of numbers");
      out.push_back(*v);
    }
    return out;
  };
  for (const auto& [k, node] : *design) {
    const std::string name(k.str());
    const std::string key = "design." + name;
    if (name == "controllers") {
      const auto* a = node.as_array();
      if (a == nullptr) r.fail(key, "must be an array of controller names");
      for (const auto& x : *a) {
        const auto c = x.value<std::string>();
        if (!x.is_string() || !c) r.fail(key, "must be an array of controller names");
        if (!is_known(*c))
          r.fail(key, "unknown controller '" + *c + "' (known: " + known_list + ")");
        if (std::find(p.allowed_controllers.begin(), p.allowed_controllers.end(), *c) !=
            p.allowed_controllers.end()) {
          r.fail(key, "lists '" + *c + "' twice");
        }
        p.allowed_controllers.push_back(*c);
      }
      if (p.allowed_controllers.empty()) r.fail(key, "must list at least one controller");
      continue;
    }
    if (!is_known(name)) {
      r.fail(key, "unknown controller (known: " + known_list + "; and controllers = [...])");
    }
    const auto* t = node.as_table();
    if (t == nullptr) r.fail(key, "must be a table of the controller's design options");
    ControllerSpec spec;
    spec.type = name;
    for (const auto& [ok, ov] : *t) {
      const std::string option(ok.str());
      std::string okey = key;
      okey += '.';
      okey += option;
      if (option == "poles_rad_s") {
        spec.poles_rad_s = numbers(ov, okey);
        continue;
      }
      if (option == "Ken_Nm_rad") {
        r.fail(okey, "is the environment's, not the rig's: [plant] Ke_Nm_rad, or a plan's option");
      }
      const auto v = ov.value<double>();
      if (!ov.is_number() || !v || !std::isfinite(*v)) r.fail(okey, "must be a finite number");
      spec.options[option] = *v;
    }
    p.design[name] = spec;
  }
  for (const auto& [name, spec] : p.design) {
    if (!p.allowed_controllers.empty() &&
        std::find(p.allowed_controllers.begin(), p.allowed_controllers.end(), name) ==
            p.allowed_controllers.end()) {
      r.fail("design." + name, "is not one of design.controllers");
    }
    try {
      (void)make_controller(spec, p.plant, p.period_s);
    } catch (const std::invalid_argument& e) {
      // "controller.options.g_dm_rad_s: ..." -> design.<name>.g_dm_rad_s
      std::string field = "design." + name;
      if (const auto* f = dynamic_cast<const FieldError*>(&e)) {
        const std::string& inner = f->field();
        for (const std::string prefix : {"controller.options.", "controller."}) {
          if (inner.rfind(prefix, 0) == 0) {
            field += "." + inner.substr(prefix.size());
            break;
          }
        }
      }
      r.fail(field, e.what());
    }
  }
}

}  // namespace

ControllerSpec profile_design(const RigProfile& profile, const ControllerSpec& given) {
  const auto it = profile.design.find(given.type);
  if (it == profile.design.end()) return given;
  ControllerSpec spec = given;
  for (const auto& [k, v] : it->second.options) spec.options.emplace(k, v);
  if (spec.poles_rad_s.empty()) spec.poles_rad_s = it->second.poles_rad_s;
  return spec;
}

void require_allowed(const RigProfile& profile, const std::string& type, const std::string& field) {
  const auto& allowed = profile.allowed_controllers;
  if (allowed.empty() || std::find(allowed.begin(), allowed.end(), type) != allowed.end()) return;
  std::string list;
  for (const auto& c : allowed) list += (list.empty() ? "" : ", ") + c;
  throw ProfileError(field + ": controller '" + type + "' is not allowed on profile " +
                         profile.name + " (its [design] controllers: " + list + ")",
                     field);
}

std::vector<std::string> builtin_profiles() {
  std::vector<std::string> names;
  names.reserve(std::size(kBuiltinProfiles));
  for (const auto& p : kBuiltinProfiles) names.emplace_back(p.name);
  return names;
}

RigProfile parse_profile(const std::string& text, const std::string& source) {
  toml::table root;
  try {
    root = toml::parse(text, source);
  } catch (const toml::parse_error& e) {
    std::ostringstream msg;
    msg << source << ":" << e.source().begin.line << ": " << e.description();
    throw ProfileError(msg.str());
  }
  TomlReader r(root, source);
  // A misspelt table ([limitz]) is reported as what it is, before the keys it hides from their
  // table are reported missing.
  static constexpr std::array<std::string_view, 7> kTables = {"rig",    "plant",  "limits", "sim",
                                                              "timing", "design", "can"};
  for (const auto& [key, node] : root) {
    if (std::find(kTables.begin(), kTables.end(), key.str()) != kTables.end()) continue;
    r.fail(std::string(key.str()),
           std::string(node.is_table() ? "unknown table" : "unknown key") +
               " (known tables: rig, plant, limits, sim, timing, design, can)");
  }
  RigProfile p;
  p.source = source;
  p.name = r.string("rig.name");
  p.description = r.string_or("rig.description", "");
  p.period_s = r.positive("rig.period_s");
  p.delay_periods = static_cast<int>(r.integer_or("rig.delay_periods", 0, 0, kMaxDelayPeriods));

  PlantParams& k = p.plant;
  k.Kt_Nm_A = r.positive("plant.Kt_Nm_A");
  k.Jm_kgm2 = r.positive("plant.Jm_kgm2");
  k.Dm_Nms_rad = r.non_negative("plant.Dm_Nms_rad");
  k.Jl_kgm2 = r.positive("plant.Jl_kgm2");
  k.Ks_Nm_rad = r.positive("plant.Ks_Nm_rad");
  k.Rg = r.positive("plant.Rg");
  k.Ke_Nm_rad = r.positive("plant.Ke_Nm_rad");
  k.g_trq_rad_s = r.positive("plant.g_trq_rad_s");
  k.g_acc_rad_s = r.positive("plant.g_acc_rad_s");

  Limits& l = p.limits;
  l.current_A = r.positive("limits.current_A");
  l.torsion_torque_Nm = r.positive("limits.torsion_torque_Nm");
  l.load_velocity_rad_s = r.positive("limits.load_velocity_rad_s");
  l.load_angle_min_rad = r.finite("limits.load_angle_min_rad");
  l.load_angle_max_rad = r.finite("limits.load_angle_max_rad");
  l.disturbance_torque_Nm = r.positive("limits.disturbance_torque_Nm");
  if (l.load_angle_min_rad >= l.load_angle_max_rad) {
    r.fail("limits.load_angle_min_rad", "must be below limits.load_angle_max_rad");
  }
  p.timing.warn_worst_wakeup_s = r.positive_or("timing.warn_worst_wakeup_s", p.period_s);
  p.timing.warn_overruns = static_cast<std::uint64_t>(
      r.integer_or("timing.warn_overruns", 0, 0, std::numeric_limits<std::int32_t>::max()));
  read_sim(r, p);
  p.sim.command_delay_periods = p.delay_periods;
  read_design(r, root, p);
  p.has_can = r.has("can");
  if (p.has_can) {
    p.can = read_can_config(r, p.period_s, k.Kt_Nm_A);
    r.finish();
    try {
      check_bus_budget(p.can, p.period_s);
    } catch (const ProfileError& e) {
      throw ProfileError(p.source + ": " + e.what(), e.field());
    }
    return p;
  }
  r.finish();
  return p;
}

std::string profile_text(const std::string& name_or_path) {
  for (const auto& b : kBuiltinProfiles) {
    if (name_or_path == b.name) return std::string(b.text);
  }
  if (!std::filesystem::exists(name_or_path)) {
    std::string known;
    for (const auto& n : builtin_profiles()) known += (known.empty() ? "" : ", ") + n;
    throw ProfileError("profile '" + name_or_path + "' is neither a builtin profile (" + known +
                       ") nor a file");
  }
  std::ifstream in(name_or_path);
  std::stringstream text;
  text << in.rdbuf();
  if (!in) throw ProfileError(name_or_path + ": cannot read");
  return text.str();
}

RigProfile load_profile(const std::string& name_or_path) {
  const bool builtin = std::any_of(std::begin(kBuiltinProfiles), std::end(kBuiltinProfiles),
                                   [&](const auto& b) { return name_or_path == b.name; });
  return parse_profile(profile_text(name_or_path),
                       builtin ? "builtin:" + name_or_path : name_or_path);
}

}  // namespace jointrig
