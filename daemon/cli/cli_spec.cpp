#include "daemon/cli/cli_spec.hpp"

#include <cmath>
#include <optional>

#include "daemon/cli/cli.hpp"

namespace jointrig::cli {

namespace {

// The whole of `text` as a number, or nothing.
std::optional<double> number(const std::string& text) {
  try {
    std::size_t used = 0;
    const double v = std::stod(text, &used);
    if (used == text.size()) return v;
  } catch (const std::exception&) {
  }
  return std::nullopt;
}

std::vector<double> parse_poles(const std::string& text) {
  std::vector<double> poles;
  std::size_t begin = 0;
  for (std::size_t i = 1;; ++i) {
    const std::size_t end = text.find(',', begin);
    const std::string entry = text.substr(begin, end == std::string::npos ? end : end - begin);
    if (entry.empty()) throw BadInput("--poles", "entry " + std::to_string(i) + " is empty");
    const auto v = number(entry);
    if (!v) throw BadInput("--poles", "'" + entry + "' is not a number");
    poles.push_back(*v);
    if (end == std::string::npos) return poles;
    begin = end + 1;
  }
}

}  // namespace

void add_spec_options(CLI::App& cmd, SpecArgs& args) {
  cmd.add_option("--profile", args.profile, "Builtin profile name or TOML path")
      ->capture_default_str();
  cmd.add_option("--controller", args.controller, "Controller type")->required();
  args.poles_option =
      cmd.add_option("--poles", args.poles, "Closed-loop poles [rad/s], comma separated");
  args.ken_option =
      cmd.add_option("--ken", args.ken, "Nominal environmental stiffness K_en [N m/rad]");
  cmd.add_option("--option", args.options, "Design option key=value (SI units)");
}

ControllerSpec spec_from(const SpecArgs& a) {
  ControllerSpec spec;
  spec.type = a.controller;
  if (a.poles_option != nullptr && a.poles_option->count() > 0) {
    spec.poles_rad_s = parse_poles(a.poles);
  }
  for (const auto& kv : a.options) {
    const auto eq = kv.find('=');
    if (eq == std::string::npos || eq == 0) {
      throw BadInput("--option", "expected key=value, got '" + kv + "'");
    }
    const std::string key = kv.substr(0, eq);
    const auto v = number(kv.substr(eq + 1));
    if (!v) throw BadInput("--option", key + ": '" + kv.substr(eq + 1) + "' is not a number");
    if (!spec.options.emplace(key, *v).second) {
      throw BadInput("--option", key + " is given twice");
    }
  }
  if (a.ken_option != nullptr && a.ken_option->count() > 0) {
    const auto ken = number(a.ken);
    if (!ken) throw BadInput("--ken", "'" + a.ken + "' is not a number");
    if (!std::isfinite(*ken) || *ken <= 0.0) {
      throw BadInput("--ken", "must be positive and finite (got " + a.ken + ")");
    }
    if (spec.options.count("Ken_Nm_rad") > 0) {
      throw BadInput("--ken", "given together with --option Ken_Nm_rad; give K_en once");
    }
    spec.options["Ken_Nm_rad"] = *ken;
  }
  return spec;
}

}  // namespace jointrig::cli
