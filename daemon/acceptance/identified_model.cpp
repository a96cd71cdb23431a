#include "daemon/acceptance/identified_model.hpp"

#include <toml++/toml.h>

#include <sstream>
#include <string_view>

namespace jointrig::acceptance {
namespace {

// Where an identified value goes in the twin's profile: the torque sensor's zero is the sensor's
// offset, which the simulated rig hosts as a defect ([sim.defects], rigs/profiles/default.toml),
// so that the twin reads what this joint's sensor reads; everything else is [sim.plant].
std::string_view section_of(const std::string& key) {
  return key == "torque_offset_Nm" ? "defects" : "plant";
}

}  // namespace

std::string identified_profile_toml(const std::string& nominal_text, const RigProfile& nominal,
                                    const boost::json::object& identified,
                                    const std::string& serial, const std::string& recipe_sha256) {
  toml::table root;
  try {
    root = toml::parse(nominal_text, nominal.source);
  } catch (const toml::parse_error& e) {
    throw ProfileError(nominal.source + ": " + std::string(e.description()));
  }
  toml::table* rig = root["rig"].as_table();
  if (rig == nullptr) throw ProfileError(nominal.source + ": no [rig] table", "rig");
  rig->insert_or_assign("name", nominal.name + "-" + serial);
  rig->insert_or_assign("description", "identified model of joint " + serial +
                                           " (acceptance battery, recipe sha256 " + recipe_sha256 +
                                           "; nominal profile " + nominal.name + ")");
  if (!root.contains("sim")) root.insert("sim", toml::table{});
  toml::table* sim = root["sim"].as_table();
  if (sim == nullptr) throw ProfileError(nominal.source + ": sim is not a table", "sim");
  if (!sim->contains("plant")) sim->insert("plant", toml::table{});
  toml::table* plant = (*sim)["plant"].as_table();
  if (plant == nullptr)
    throw ProfileError(nominal.source + ": sim.plant is not a table", "sim.plant");
  for (const auto& [k, v] : identified) {
    const std::string key(k);
    if (!v.is_number()) {
      throw ProfileError("identified." + key + ": must be a number", "identified." + key);
    }
    toml::table* section = plant;
    if (section_of(key) == "defects") {
      if (!sim->contains("defects")) sim->insert("defects", toml::table{});
      section = (*sim)["defects"].as_table();
      if (section == nullptr)
        throw ProfileError(nominal.source + ": sim.defects is not a table", "sim.defects");
    }
    section->insert_or_assign(key, v.to_number<double>());
  }
  std::ostringstream out;
  out << "# Identified model of joint " << serial << ", written by `jointrig accept`.\n"
      << "# The nominal profile " << nominal.name << " (" << nominal.source
      << ") with the battery's identified values in [sim.plant] (the sensor zero in\n"
      << "# [sim.defects]).\n"
      << root << "\n";
  std::string text = out.str();
  try {
    (void)parse_profile(text, "identified model of " + serial);
  } catch (const ProfileError& e) {
    // Name the identified key when it is the one refused.
    for (const auto& [k, v] : identified) {
      const std::string field =
          "sim." + std::string(section_of(std::string(k))) + "." + std::string(k);
      if (e.field() == field || std::string(e.what()).find(field) != std::string::npos) {
        throw ProfileError(std::string("identified.") + std::string(k) + ": " + e.what(),
                           "identified." + std::string(k));
      }
    }
    throw;
  }
  return text;
}

}  // namespace jointrig::acceptance
