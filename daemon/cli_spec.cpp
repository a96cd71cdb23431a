#include "daemon/cli_spec.hpp"

#include "daemon/cli.hpp"

namespace jointrig::cli {

void add_spec_options(CLI::App& cmd, SpecArgs& args) {
  cmd.add_option("--profile", args.profile, "Builtin profile name or TOML path")
      ->capture_default_str();
  cmd.add_option("--controller", args.controller, "Controller type")->required();
  cmd.add_option("--poles", args.poles, "Closed-loop poles [rad/s], comma separated")
      ->delimiter(',');
  cmd.add_option("--ken", args.ken, "Nominal environmental stiffness K_en [N m/rad]");
  cmd.add_option("--option", args.options, "Design option key=value (SI units)");
}

ControllerSpec spec_from(const SpecArgs& a) {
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

}  // namespace jointrig::cli
