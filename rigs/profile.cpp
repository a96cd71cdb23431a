#include "rigs/profile.hpp"

#include <algorithm>
#include <array>
#include <filesystem>
#include <fstream>
#include <limits>
#include <sstream>
#include <string_view>

#include "rigs/builtin_profiles.hpp"
#include "rigs/toml_reader.hpp"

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

}  // namespace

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
  static constexpr std::array<std::string_view, 5> kTables = {"rig", "plant", "limits", "sim",
                                                              "timing"};
  for (const auto& [key, node] : root) {
    if (std::find(kTables.begin(), kTables.end(), key.str()) != kTables.end()) continue;
    r.fail(std::string(key.str()), std::string(node.is_table() ? "unknown table" : "unknown key") +
                                       " (known tables: rig, plant, limits, sim, timing)");
  }
  RigProfile p;
  p.source = source;
  p.name = r.string("rig.name");
  p.description = r.string_or("rig.description", "");
  p.period_s = r.positive("rig.period_s");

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
  r.finish();
  return p;
}

RigProfile load_profile(const std::string& name_or_path) {
  for (const auto& b : kBuiltinProfiles) {
    if (name_or_path == b.name)
      return parse_profile(std::string(b.text), "builtin:" + name_or_path);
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
  return parse_profile(text.str(), name_or_path);
}

}  // namespace jointrig
