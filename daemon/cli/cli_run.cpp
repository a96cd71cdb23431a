// jointrig run PLAN.json [--out DIR] [--hdf5 FILE] [--profile P] [--override-stability]
// Runs one experiment offline on the simulated rig, as fast as possible; prints its metrics and,
// with --out, writes DIR/samples.csv and DIR/metrics.json; with --hdf5, every channel of every
// tick to FILE (daemon/results/hdf5_export.hpp). A bad plan exits 2 and writes nothing, and so does
// a plan whose loop is unstable on the profile's discrete model with its delay (the daemon's
// pre-run check, daemon/plan/stability_check.hpp), unless --override-stability (or the plan's
// "override_stability": true) runs it anyway. A failed verdict (a trip, an early end, an
// unstable point, a failed expectation) exits 1.

#include <cctype>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <sstream>

#include "daemon/cli/cli.hpp"
#include "daemon/engine/experiment_run.hpp"
#include "daemon/plan/plan.hpp"
#include "daemon/plan/stability_check.hpp"
#include "daemon/results/hdf5_export.hpp"
#include "web/json_text.hpp"

namespace jointrig::cli {

namespace {

struct RunArgs {
  std::string plan;
  std::string out;
  std::string hdf5;
  std::string profile = "default";
  bool override_stability = false;
};

std::string text(const boost::json::value& v) {
  if (v.is_string()) return std::string(v.as_string());
  if (v.is_double()) {
    char buf[32];
    std::snprintf(buf, sizeof buf, "%.6g", v.get_double());
    return buf;
  }
  return boost::json::serialize(v);
}

void print_text(const boost::json::object& doc) {
  std::cout << text(doc.at("type")) << " with " << text(doc.at("controller")) << " on profile "
            << text(doc.at("profile")) << ": " << (doc.at("failed").as_bool() ? "FAILED" : "ok")
            << "\n";
  for (const auto& r : doc.at("verdict").at("reasons").as_array()) {
    std::cout << "  FAILED: " << text(r) << "\n";
  }
  for (const auto& e : doc.at("expectations").as_array()) {
    const auto& x = e.as_object();
    std::string status(x.at("status").as_string());
    for (auto& c : status) c = static_cast<char>(std::toupper(static_cast<unsigned char>(c)));
    std::cout << "  " << status << " expect." << text(x.at("metric"));
    if (!x.at("point").is_null()) {  // the API's index from 0; text numbers points from 1
      std::cout << " (point " << x.at("point").to_number<std::int64_t>() + 1 << ")";
    }
    std::cout << ": " << text(x.at("reason")) << "\n";
  }
  for (const auto& [k, v] : doc.at("metrics").as_object()) {
    if (v.is_array()) {
      if (v.as_array().size() > 8) continue;  // spectra: see metrics.json
      std::size_t n = 0;
      for (const auto& p : v.as_array()) {  // ke_sweep points, numbered from 1 as in the reasons
        std::cout << "  - point " << ++n << ":";
        for (const auto& [pk, pv] : p.as_object()) std::cout << " " << pk << "=" << text(pv);
        std::cout << "\n";
      }
      continue;
    }
    std::cout << "  " << k << " = " << text(v) << "\n";
  }
}

}  // namespace

Verb add_run(CLI::App& app, const Common& common) {
  auto args = std::make_shared<RunArgs>();
  auto* cmd = app.add_subcommand("run", "Run one experiment plan offline on the simulated rig");
  cmd->add_option("plan", args->plan, "Experiment plan (JSON)")->required();
  cmd->add_option("--out", args->out, "Directory for samples.csv and metrics.json");
  cmd->add_option("--hdf5", args->hdf5, "HDF5 file for every channel of every tick");
  cmd->add_option("--profile", args->profile, "Builtin profile name or TOML path")
      ->capture_default_str();
  cmd->add_flag("--override-stability", args->override_stability,
                "Run even if the loop is unstable on the profile's discrete model with its delay");
  return [args, &common]() {
    std::ifstream in(args->plan);
    if (!in) throw FieldError("plan", args->plan + ": cannot read the plan");
    std::stringstream text;
    text << in.rdbuf();
    const RigProfile profile = load_profile(args->profile);
    const auto plan = for_profile(parse_plan(text.str()), profile);
    check_plan(*plan, profile);
    const StabilityReport stability = check_stability(*plan, profile);
    if (stability.refuses()) {
      if (!args->override_stability && !plan->override_stability) {
        throw BadInput("controller", "stability: " + stability.summary +
                                         " (--override-stability runs it anyway)");
      }
      std::cerr << "jointrig: stability check overridden: " << stability.summary << "\n";
    }
    const ExperimentResult result = run_experiment(*plan, profile);
    const boost::json::object doc = result_document(*plan, profile, result);
    if (!args->hdf5.empty()) {
      try {
        write_result_hdf5(args->hdf5, boost::json::parse(text.str()), *plan, profile, result, doc,
                          common.software_version);
      } catch (const std::exception& e) {
        std::cerr << "jointrig: " << e.what() << "\n";
        return kExitFailed;
      }
    }
    if (!args->out.empty()) {
      try {
        const std::filesystem::path dir(args->out);
        std::filesystem::create_directories(dir);
        write_samples_csv(dir / "samples.csv", *plan, profile, result);
        std::ofstream m(dir / "metrics.json");
        m << json_text_pretty(doc) << "\n";
        if (!m) throw std::runtime_error((dir / "metrics.json").string() + ": write failed");
      } catch (const std::exception& e) {
        std::cerr << "jointrig: " << e.what() << "\n";
        return kExitFailed;
      }
    }
    if (common.json) {
      print_json(doc);
    } else {
      print_text(doc);
    }
    return result.failed ? kExitFailed : kExitOk;
  };
}

}  // namespace jointrig::cli
