#pragma once
// The controller options shared by the verbs that build a controller (design, analyze):
// --profile P --controller C [--poles a,b,c] [--ken K] [--option key=value]...

#include <CLI/CLI.hpp>
#include <string>
#include <vector>

#include "rt_core/controllers/controller.hpp"

namespace jointrig::cli {

struct SpecArgs {
  std::string profile = "default";
  std::string controller;
  std::string poles;                          ///< --poles as typed: comma-separated numbers [rad/s]
  std::string ken;                            ///< --ken as typed [N m/rad]
  const CLI::Option* poles_option = nullptr;  ///< set by add_spec_options: was --poles given?
  const CLI::Option* ken_option = nullptr;    ///< set by add_spec_options: was --ken given?
  std::vector<std::string> options;
};

/// Registers --profile, --controller (required), --poles, --ken and --option on `cmd`.
void add_spec_options(CLI::App& cmd, SpecArgs& args);

/// The ControllerSpec the options describe. Throws BadInput naming the option ("--poles",
/// "--ken", "--option") for a malformed number, an empty --poles entry, a --ken that is not
/// positive and finite, an --option key given twice, or --ken together with
/// --option Ken_Nm_rad=... (two sources for one value).
ControllerSpec spec_from(const SpecArgs& args);

}  // namespace jointrig::cli
