#pragma once
// One test of the acceptance battery (issue 14): the experiments it runs on the rig, and the
// named measurements, with SI units, that it computes from their records. The battery
// (battery.hpp) runs the recipe's tests in order, evaluates each measurement against the
// recipe's limits (daemon/plan/expectations.hpp: PASS, MARGINAL or FAIL) and streams the report.
//
// A test only drives the rig through a RunExecutor (run_experiment() of
// daemon/engine/experiment_run.hpp), so the same test runs offline on the simulated rig
// (OfflineExecutor), in the daemon's queue on its real-time loop, and on the CAN rig unchanged.
//
// Failure modes:
//   - a run trips, is aborted or ends early: run() throws TestError with the reason (and the
//     trip); the battery records the test as ERROR, keeps what came before, and the joint is left
//     safe (every run ends through the loop's ramp to zero);
//   - a measurement that cannot be computed (no motion detected, a fit that does not converge)
//     is returned with an empty value and a detail: it FAILs against its limits.

#include <boost/json/object.hpp>
#include <optional>
#include <span>
#include <stdexcept>
#include <stop_token>
#include <string>
#include <string_view>
#include <vector>

#include "daemon/engine/experiment_run.hpp"
#include "rigs/profile/profile.hpp"

namespace jointrig::acceptance {

/// What a test promises to measure; a recipe's limits are checked against these (name known,
/// unit equal).
struct MeasurementSpec {
  std::string name;  ///< e.g. "kt_Nm_A"
  std::string unit;  ///< SI, as metric_unit() spells it: "N m/A", "N m", "N m s/rad", "%", ...
  std::string description;
};

struct Measurement {
  std::string name;
  std::string unit;
  std::optional<double> value;  ///< empty: could not be measured (see detail)
  std::string detail;           ///< how it was obtained, or why it is missing
};

/// A plot for the certificate: named series of (x, y) in stated units.
struct PlotSeries {
  std::string name;
  std::vector<double> x;
  std::vector<double> y;
};
struct Plot {
  std::string id;  ///< "torque_twist", "friction_map", "frf", "step", "contact", ...
  std::string title;
  std::string x_label;  ///< with unit: "torsion torque [N m]"
  std::string y_label;
  std::vector<PlotSeries> series;
};

struct TestOutput {
  std::vector<Measurement> measurements;
  std::vector<Plot> plots;
  /// Identified plant and friction values this test contributes to the joint's identified
  /// model (the rig profile the battery writes): keys as in a profile's [sim.plant]
  /// ("Jm_kgm2", "Ks_Nm_rad", "coulomb_Nm", ...), values in SI.
  boost::json::object identified;
};

/// What a test may use while it runs.
struct TestContext {
  const RigProfile& profile;  ///< the nominal profile of the joint's variant
  RunExecutor& executor;      ///< the rig the runs go to
  std::stop_token stop;       ///< the battery was aborted: throw TestError promptly
  /// The recipe's settings for this test ([tests.<name>] minus the limits); may be empty.
  const boost::json::object& settings;
  /// Everything earlier tests identified (TestOutput::identified merged in order).
  const boost::json::object& identified;
  /// The controller the battery judges (recipe's `controller`, e.g. "ttc_mnc").
  std::string controller;
};

/// A test could not run to its end (trip, abort, early end of a run, a failed gate's own
/// precondition): the battery records ERROR with this reason.
class TestError : public std::runtime_error {
 public:
  explicit TestError(const std::string& reason, std::optional<TripRecord> trip = std::nullopt)
      : std::runtime_error(reason), trip_(trip) {}
  [[nodiscard]] const std::optional<TripRecord>& trip() const { return trip_; }

 private:
  std::optional<TripRecord> trip_;
};

class AcceptanceTest {
 public:
  virtual ~AcceptanceTest() = default;
  /// The recipe's name of the test: "self_check", "kt", "breakaway", "friction",
  /// "torque_twist", "frf", "drivability", "ttc_step", "contact", "ke_robustness".
  [[nodiscard]] virtual std::string_view name() const = 0;
  /// A gate stops the battery when any of its measurements FAILs (the self-check).
  [[nodiscard]] virtual bool is_gate() const { return false; }
  [[nodiscard]] virtual std::vector<MeasurementSpec> measurements() const = 0;
  /// Runs the test's experiments on ctx.executor and computes its measurements. Throws
  /// TestError when a run did not end normally.
  virtual TestOutput run(TestContext& ctx) const = 0;
};

/// Every test the battery knows, in the battery's order (registry.cpp).
std::span<const AcceptanceTest* const> all_tests();
/// nullptr when `name` is unknown.
const AcceptanceTest* find_test(std::string_view name);

}  // namespace jointrig::acceptance
