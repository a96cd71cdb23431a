// jointrig design --profile P --controller C [--poles a,b,c] [--ken K] [--option key=value]...
// Prints the designed gains and the derived frequencies (SI) of one controller on one profile.

#include <algorithm>
#include <iostream>

#include "daemon/cli.hpp"
#include "daemon/cli_spec.hpp"
#include "rigs/profile.hpp"
#include "rt_core/controller.hpp"

namespace jointrig::cli {

namespace {

boost::json::object to_json(const std::vector<std::pair<std::string, double>>& values) {
  boost::json::object o;
  for (const auto& [k, v] : values) o[k] = v;
  return o;
}

}  // namespace

Verb add_design(CLI::App& app, const Common& common) {
  auto args = std::make_shared<SpecArgs>();
  auto* cmd = app.add_subcommand("design", "Design a controller's gains for a rig profile");
  add_spec_options(*cmd, *args);
  return [args, &common]() {
    const RigProfile profile = load_profile(args->profile);
    const Design d = design_controller(spec_from(*args), profile.plant);
    const PlantParams& p = profile.plant;
    std::vector<std::pair<std::string, double>> freq = {
        {"omega_a_rad_s", p.omega_a()},
        {"omega_r_rad_s", p.omega_r()},
        {"omega_ae_rad_s", p.omega_ae()},
        {"omega_ar_rad_s", p.omega_ar()},
    };
    // A design's own value (e.g. omega_ae for its K_en) replaces the profile's of the same name.
    for (const auto& kv : d.frequencies) {
      const auto it = std::find_if(freq.begin(), freq.end(),
                                   [&](const auto& f) { return f.first == kv.first; });
      if (it == freq.end()) {
        freq.push_back(kv);
      } else {
        it->second = kv.second;
      }
    }
    if (common.json) {
      print_json({{"controller", d.controller},
                  {"profile", profile.name},
                  {"reference", d.reference},
                  {"gains", to_json(d.gains)},
                  {"frequencies", to_json(freq)}});
    } else {
      std::cout << "controller " << d.controller << " on profile " << profile.name
                << " (ref = " << d.reference << ")\n";
      for (const auto& [k, v] : d.gains) std::cout << "  " << k << " = " << v << "\n";
      for (const auto& [k, v] : freq) std::cout << "  " << k << " = " << v << "\n";
    }
    return kExitOk;
  };
}

}  // namespace jointrig::cli
