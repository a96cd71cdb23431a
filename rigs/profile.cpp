#include "rigs/profile.hpp"

#include <filesystem>
#include <fstream>
#include <sstream>

#include "rigs/builtin_profiles.hpp"
#include "rigs/toml_reader.hpp"

namespace jointrig {

std::vector<std::string> builtin_profiles() {
  std::vector<std::string> names;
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
