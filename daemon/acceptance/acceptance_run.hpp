#pragma once
// One acceptance of one joint, start to end, on any RunExecutor (the offline simulated rig of
// `jointrig accept`, or the daemon's): the battery (battery.hpp) with its report streamed to
// DIR/report.ndjson line by line, then DIR/certificate.html (certificate.hpp) and the identified
// model DIR/identified.toml (identified_model.hpp). Also the golden-unit limits of
// `jointrig accept limits`.

#include <boost/json/object.hpp>
#include <filesystem>
#include <optional>
#include <stop_token>
#include <string>
#include <vector>

#include "daemon/acceptance/battery.hpp"
#include "daemon/acceptance/recipe.hpp"

namespace jointrig::acceptance {

struct AcceptanceRequest {
  const Recipe& recipe;
  const RigProfile& profile;        ///< the nominal profile
  const std::string& profile_toml;  ///< its text (profile_text()), for the identified model
  RunExecutor& executor;
  TestLookup lookup;
  boost::json::object joint;  ///< {"serial", ...}
  std::string software_version;
  std::stop_token stop;
  std::optional<std::filesystem::path> out_dir;  ///< created if missing; none: nothing written
  ReportSink on_record;                          ///< also told each record (may be empty)
};

struct AcceptanceOutcome {
  BatteryResult result;
  std::vector<boost::json::object> records;  ///< the report
  std::string identified_toml;   ///< the identified model ("" when it could not be made)
  std::string identified_error;  ///< why not
  std::filesystem::path report, certificate, identified;  ///< files written (empty: none)
};

/// Runs the acceptance. Throws std::runtime_error when a file cannot be written.
AcceptanceOutcome run_acceptance(const AcceptanceRequest& req);

/// A recipe from golden units' reports: `base` (the recipe they were run with; each report's
/// header must carry its hash) with each measurement's limits set to mean -/+ sigma standard
/// deviations (the sample standard deviation over the reports) and no marginal band. At least
/// two reports, each with a value for every measurement. `version` is the new recipe's version.
/// Throws FieldError naming "--from-golden" (with the report) or "--sigma".
Recipe golden_recipe(
    const Recipe& base,
    const std::vector<std::pair<std::string, std::vector<boost::json::object>>>& reports,
    double sigma, const std::string& version);

}  // namespace jointrig::acceptance
