// jointrig design --profile P --controller C [--poles a,b,c] [--ken K] [--option key=value]...
// Prints the designed gains and the derived frequencies (SI) of one controller on one profile.

#include <algorithm>
#include <iostream>

#include "daemon/cli.hpp"
#include "rigs/profile.hpp"
#include "rt_core/controller.hpp"

namespace jointrig::cli {

namespace {

struct DesignArgs {
  std::string profile = "default";
  std::string controller;
  std::vector<double> poles;
  double ken = 0.0;
  std::vector<std::string> options;
};

ControllerSpec spec_from(const DesignArgs& a) {
  ControllerSpec spec;
  spec.type = a.controller;
  spec.poles_rad_s = a.poles;
  if (a.ken != 0.0) spec.options["Ken_Nm_rad"] = a.ken;
  for (const auto& kv : a.options) {
    const auto eq = kv.find('=');
    if (eq == std::string::npos || eq == 0) {
      throw BadInput("--option: expected key=value, got '" + kv + "'");
    }
    const std::string key = kv.substr(0, eq);
    try {
      std::size_t used = 0;
      const double v = std::stod(kv.substr(eq + 1), &used);
      if (used != kv.size() - eq - 1) throw std::invalid_argument("trailing characters");
      spec.options[key] = v;
    } catch (const std::exception&) {
      throw BadInput("--option " + key + ": '" + kv.substr(eq + 1) + "' is not a number");
    }
  }
  return spec;
}

boost::json::object to_json(const std::vector<std::pair<std::string, double>>& values) {
  boost::json::object o;
  for (const auto& [k, v] : values) o[k] = v;
  return o;
}

}  // namespace

Verb add_design(CLI::App& app, const Common& common) {
  auto args = std::make_shared<DesignArgs>();
  auto* cmd = app.add_subcommand("design", "Design a controller's gains for a rig profile");
  cmd->add_option("--profile", args->profile, "Builtin profile name or TOML path")
      ->capture_default_str();
  cmd->add_option("--controller", args->controller, "Controller type")->required();
  cmd->add_option("--poles", args->poles, "Closed-loop poles [rad/s], comma separated")
      ->delimiter(',');
  cmd->add_option("--ken", args->ken, "Nominal environmental stiffness K_en [N m/rad]");
  cmd->add_option("--option", args->options, "Design option key=value (SI units)");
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
