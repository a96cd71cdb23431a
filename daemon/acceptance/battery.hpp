#pragma once
// The acceptance battery (issue 14): runs a recipe's tests in order on a RunExecutor, judges
// each measurement against the recipe's limits with expectations' evaluate() (PASS, MARGINAL or
// FAIL, with the limit and the reason), and hands each report record to a sink as soon as it is
// known, so that an aborted or killed battery keeps what it finished (report.hpp writes them as
// line-delimited JSON; report_schema.json is their schema).
//
// Records, in order: one "header" (joint, recipe with its hash, software version, profile);
// per test its "measurement" records, then a "test" record (status, plots, identified values,
// times) or a "test_error" record (the reason and the trip); a final "verdict".
//
// The battery's verdict:
//   error     a test could not run to its end (TestError: a trip, an early end, an abort; or any
//             other exception), the battery was aborted, or a gate test had a failing
//             measurement; the battery stops there and the remaining tests are listed as skipped.
//             The evidence is incomplete, so this wins over fail.
//   fail      any measurement failed;
//   marginal  any measurement was marginal;
//   pass      otherwise.
// The joint is left safe after an error: every run ends through the loop's ramp to zero, and an
// abort (the stop token) sets the running run's abort flag, which ends it the same way.

#include <boost/json/object.hpp>
#include <functional>
#include <optional>
#include <stop_token>
#include <string>
#include <string_view>
#include <vector>

#include "daemon/acceptance/acceptance_test.hpp"
#include "daemon/acceptance/recipe.hpp"
#include "daemon/plan/expectations.hpp"

namespace jointrig::acceptance {

enum class BatteryVerdict { pass, marginal, fail, error };
std::string_view to_string(BatteryVerdict v);

/// The report's format name, in its header record.
inline constexpr std::string_view kReportFormat = "jointrig.acceptance.report/1";

struct BatteryInput {
  const Recipe& recipe;
  const RigProfile& profile;  ///< the nominal profile of the joint's variant
  RunExecutor& executor;
  TestLookup lookup;  ///< find_test in production
  /// The joint record for the header: at least {"serial"}; the store's record when there is one
  /// (variant, firmware, calibration, ...).
  boost::json::object joint;
  std::string software_version;
  std::stop_token stop;  ///< a stop request aborts the battery (ERROR, finished results kept)
};

struct MeasurementResult {
  std::string test;
  ExpectResult result;  ///< unit is the recipe's
  std::string detail;   ///< the test's: how it was obtained, or why it is missing
};

struct TestResult {
  std::string name;
  enum class Status { ok, error, skipped } status = Status::skipped;
  std::string error;  ///< for error: the reason
  std::optional<TripRecord> trip;
  bool gate = false;
  double wall_time_s = 0.0;
  double sim_time_s = 0.0;  ///< ticks run times the rig's period
};

struct BatteryResult {
  BatteryVerdict verdict = BatteryVerdict::error;
  std::vector<std::string> reasons;  ///< why it is not pass: each failure, error and skip
  std::vector<MeasurementResult> measurements;
  std::vector<TestResult> tests;   ///< every test of the recipe, in order
  boost::json::object identified;  ///< every test's identified values, merged in order
  double wall_time_s = 0.0;
  double sim_time_s = 0.0;
};

/// Receives each record when it is complete. May throw (a report that cannot be written): the
/// battery then stops and the exception propagates.
using ReportSink = std::function<void(const boost::json::object& record)>;

/// Runs the battery. Throws only what the sink throws.
BatteryResult run_battery(const BatteryInput& in, const ReportSink& sink);

/// A measurement's record ({"record": "measurement", ...}).
boost::json::object measurement_record(const MeasurementResult& m);

}  // namespace jointrig::acceptance
