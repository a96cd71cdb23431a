#pragma once
// The controller options shared by the verbs that build a controller (design, analyze):
// --profile P --controller C [--poles a,b,c] [--ken K] [--option key=value]...

#include <CLI/CLI.hpp>
#include <string>
#include <vector>

#include "rt_core/controller.hpp"

namespace jointrig::cli {

struct SpecArgs {
  std::string profile = "default";
  std::string controller;
  std::vector<double> poles;
  double ken = 0.0;
  std::vector<std::string> options;
};

/// Registers --profile, --controller (required), --poles, --ken and --option on `cmd`.
void add_spec_options(CLI::App& cmd, SpecArgs& args);

/// The ControllerSpec the options describe; throws BadInput naming a malformed --option.
ControllerSpec spec_from(const SpecArgs& args);

}  // namespace jointrig::cli
