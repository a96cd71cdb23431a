// jointrig accept --serial S --recipe R [--profile P] [--out DIR] [--json]
//   Runs a recipe's acceptance battery on joint S offline on the simulated rig (OfflineExecutor),
//   as fast as possible; with --out writes DIR/report.ndjson (streamed, one record per line),
//   DIR/certificate.html and DIR/identified.toml (a rig profile for --profile). Prints each
//   measurement's verdict as it completes (--json: one document at the end). Exits 0 pass or
//   marginal, 1 fail or error (or an output that could not be written), 2 bad input.
// jointrig accept limits --recipe R --from-golden DIR_OR_REPORT... [--sigma 4] [--out FILE]
//   Writes R with each measurement's limits set to the golden units' mean -/+ sigma standard
//   deviations (daemon/acceptance/acceptance_run.hpp), to FILE or stdout. Each golden argument is
//   a report.ndjson or a directory holding one, of a battery that finished with recipe R.
// jointrig accept certificate REPORT.ndjson [--out FILE]
//   Renders the certificate of a stored report again (to FILE or stdout).

#include <cctype>
#include <filesystem>
#include <fstream>
#include <iostream>

#include "daemon/acceptance/acceptance_run.hpp"
#include "daemon/acceptance/certificate.hpp"
#include "daemon/acceptance/report.hpp"
#include "daemon/cli/cli.hpp"
#include "daemon/engine/experiment_run.hpp"
#include "rigs/profile/profile.hpp"

namespace jointrig::cli {

namespace {

namespace json = boost::json;
using namespace jointrig::acceptance;

struct AcceptArgs {
  std::string serial;
  std::string recipe;
  std::string profile = "default";
  std::string out;
  // limits
  std::vector<std::string> golden;
  double sigma = 4.0;
  std::string limits_out;
  // certificate
  std::string report;
  std::string certificate_out;
};

std::string upper(std::string s) {
  for (char& c : s) c = static_cast<char>(std::toupper(static_cast<unsigned char>(c)));
  return s;
}

void print_record(const json::object& r) {
  const auto kind = r.at("record").as_string();
  if (kind == "measurement") {
    std::cout << "  " << upper(std::string(r.at("verdict").as_string())) << " "
              << std::string(r.at("test").as_string()) << "."
              << std::string(r.at("name").as_string()) << ": "
              << std::string(r.at("reason").as_string()) << "\n";
  } else if (kind == "test_error") {
    std::cout << "  ERROR " << std::string(r.at("test").as_string()) << ": "
              << std::string(r.at("reason").as_string()) << "\n";
  } else if (kind == "test") {
    std::cout << "  - " << std::string(r.at("test").as_string()) << " done\n";
  }
  std::cout.flush();
}

void check_serial(const std::string& serial) {
  if (serial.empty()) throw BadInput("--serial", "required: the joint's serial number");
  if (serial.size() > 64) throw BadInput("--serial", "at most 64 characters");
  for (const char c : serial) {
    if (std::isalnum(static_cast<unsigned char>(c)) == 0 && c != '-' && c != '_' && c != '.') {
      throw BadInput("--serial", "'" + serial + "': only letters, digits, '-', '_' and '.'");
    }
  }
}

int run_limits(const AcceptArgs& a, const Common& common) {
  if (a.recipe.empty()) throw BadInput("--recipe", "required: the recipe the golden units ran");
  const Recipe base = load_recipe(a.recipe, find_test);
  std::vector<std::pair<std::string, std::vector<json::object>>> reports;
  for (const auto& g : a.golden) {
    std::filesystem::path p(g);
    if (std::filesystem::is_directory(p)) p /= "report.ndjson";
    std::vector<json::object> records;
    try {
      records = read_report(p);
      validate_report(records, true);
    } catch (const std::exception& e) {
      throw BadInput("--from-golden", p.string() + ": " + e.what());
    }
    reports.emplace_back(p.string(), std::move(records));
  }
  const Recipe golden = golden_recipe(base, reports, a.sigma, base.version + "+golden");
  const std::string text = recipe_toml(golden);
  (void)parse_recipe(text, "the golden recipe", golden.name, find_test);  // reads back
  if (a.limits_out.empty()) {
    std::cout << text;
  } else {
    std::ofstream out(a.limits_out, std::ios::trunc);
    out << text;
    out.flush();
    if (!out) {
      std::cerr << "jointrig: " << a.limits_out << ": cannot write\n";
      return kExitFailed;
    }
    if (common.json) {
      print_json(
          json::object{{"recipe", a.limits_out}, {"golden", reports.size()}, {"sigma", a.sigma}});
    }
  }
  return kExitOk;
}

int run_certificate(const AcceptArgs& a) {
  std::vector<json::object> records;
  try {
    records = read_report(a.report);
    validate_report(records, false);
  } catch (const std::exception& e) {
    throw BadInput("report", a.report + ": " + e.what());
  }
  const std::string html = certificate_html(records);
  if (a.certificate_out.empty()) {
    std::cout << html;
    return kExitOk;
  }
  std::ofstream out(a.certificate_out, std::ios::trunc);
  out << html;
  out.flush();
  if (!out) {
    std::cerr << "jointrig: " << a.certificate_out << ": cannot write\n";
    return kExitFailed;
  }
  return kExitOk;
}

}  // namespace

Verb add_accept(CLI::App& app, const Common& common) {
  auto args = std::make_shared<AcceptArgs>();
  auto* cmd = app.add_subcommand(
      "accept", "Run the acceptance battery of a recipe on a joint, offline on the simulated rig");
  cmd->add_option("--serial", args->serial, "The joint's serial number");
  cmd->add_option("--recipe", args->recipe, "Acceptance recipe (TOML)");
  cmd->add_option("--profile", args->profile, "Nominal rig profile: builtin name or TOML path")
      ->capture_default_str();
  cmd->add_option("--out", args->out,
                  "Directory for report.ndjson, certificate.html and identified.toml");
  auto* limits = cmd->add_subcommand(
      "limits", "Write a recipe whose limits are the golden units' mean -/+ sigma std devs");
  limits->add_option("--recipe", args->recipe, "The recipe the golden units were run with");
  limits->add_option("--from-golden", args->golden, "Golden units' reports (or their DIRs)")
      ->required()
      ->expected(2, -1);
  limits->add_option("--sigma", args->sigma, "Half width of the limits in standard deviations")
      ->capture_default_str();
  limits->add_option("--out", args->limits_out, "File for the recipe (default: stdout)");
  auto* certificate =
      cmd->add_subcommand("certificate", "Render the certificate of a stored report again");
  certificate->add_option("report", args->report, "report.ndjson")->required();
  certificate->add_option("--out", args->certificate_out, "File for the HTML (default: stdout)");
  return [args, limits, certificate, &common]() {
    if (limits->parsed()) return run_limits(*args, common);
    if (certificate->parsed()) return run_certificate(*args);
    check_serial(args->serial);
    if (args->recipe.empty()) throw BadInput("--recipe", "required: the acceptance recipe");
    const std::string profile_toml = profile_text(args->profile);
    const RigProfile profile = load_profile(args->profile);
    const Recipe recipe = load_recipe(args->recipe, find_test);
    OfflineExecutor executor(profile);
    std::optional<std::filesystem::path> out_dir;
    if (!args->out.empty()) out_dir = args->out;
    const bool json_out = common.json;
    if (!json_out) {
      std::cout << "acceptance of joint " << args->serial << " with recipe " << recipe.name << " "
                << recipe.version << " (sha256 " << recipe.sha256.substr(0, 12)
                << "...) on profile " << profile.name << "\n";
    }
    AcceptanceOutcome outcome;
    try {
      outcome = run_acceptance({recipe, profile, profile_toml, executor, find_test,
                                json::object{{"serial", args->serial},
                                             {"variant", recipe.variant},
                                             {"nominal_profile", profile.name}},
                                common.software_version, std::stop_token{}, out_dir,
                                json_out ? ReportSink{} : ReportSink{print_record}});
    } catch (const std::runtime_error& e) {  // a file that could not be written
      std::cerr << "jointrig: " << e.what() << "\n";
      return kExitFailed;
    }
    const BatteryResult& r = outcome.result;
    if (json_out) {
      json::array reasons;
      for (const auto& s : r.reasons) reasons.emplace_back(s);
      json::array measurements;
      for (const auto& m : r.measurements) measurements.push_back(measurement_record(m));
      print_json(json::object{
          {"serial", args->serial},
          {"recipe", recipe_json(recipe)},
          {"verdict", to_string(r.verdict)},
          {"reasons", std::move(reasons)},
          {"measurements", std::move(measurements)},
          {"identified", r.identified},
          {"identified_error", outcome.identified_error.empty()
                                   ? json::value(nullptr)
                                   : json::value(outcome.identified_error)},
          {"report",
           outcome.report.empty() ? json::value(nullptr) : json::value(outcome.report.string())},
          {"certificate", outcome.certificate.empty() ? json::value(nullptr)
                                                      : json::value(outcome.certificate.string())},
          {"identified_profile", outcome.identified.empty()
                                     ? json::value(nullptr)
                                     : json::value(outcome.identified.string())},
          {"wall_time_s", r.wall_time_s},
          {"sim_time_s", r.sim_time_s}});
    } else {
      for (const auto& s : r.reasons) std::cout << "  reason: " << s << "\n";
      if (!outcome.identified_error.empty()) {
        std::cout << "  identified model not written: " << outcome.identified_error << "\n";
      }
      std::cout << "joint " << args->serial << ": " << upper(std::string(to_string(r.verdict)))
                << " (" << r.sim_time_s << " s simulated in " << r.wall_time_s << " s)\n";
    }
    if (!outcome.identified_error.empty() && out_dir) return kExitFailed;
    return r.verdict == BatteryVerdict::pass || r.verdict == BatteryVerdict::marginal ? kExitOk
                                                                                      : kExitFailed;
  };
}

}  // namespace jointrig::cli
