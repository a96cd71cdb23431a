// jointrig design --profile P --controller C [--poles a,b,c] [--ken K] [--option key=value]...
// Prints the designed gains and the derived frequencies (SI) of one controller on one profile.

#include <iostream>

#include "daemon/cli/cli.hpp"
#include "daemon/cli/cli_spec.hpp"
#include "daemon/plan/design_document.hpp"
#include "rigs/profile/profile.hpp"
#include "rt_core/controllers/controller.hpp"

namespace jointrig::cli {

Verb add_design(CLI::App& app, const Common& common) {
  auto args = std::make_shared<SpecArgs>();
  auto* cmd = app.add_subcommand("design", "Design a controller's gains for a rig profile");
  add_spec_options(*cmd, *args);
  return [args, &common]() {
    const RigProfile profile = load_profile(args->profile);
    const Design d = design_controller(profile_design(profile, spec_from(*args)), profile.plant);
    if (common.json) {
      print_json(design_document(d, profile));
    } else {
      std::cout << "controller " << d.controller << " on profile " << profile.name
                << " (ref = " << d.reference << ")\n";
      for (const auto& [k, v] : d.gains) {
        std::cout << "  " << k << " = " << v << " [" << design_unit(d.controller, k) << "]\n";
      }
      for (const auto& [k, v] : design_frequencies(d, profile.plant)) {
        std::cout << "  " << k << " = " << v << " [" << design_unit(d.controller, k) << "]\n";
      }
    }
    return kExitOk;
  };
}

}  // namespace jointrig::cli
