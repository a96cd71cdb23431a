#pragma once
// The runner of the daemon's queue (daemon/engine/experiment_runner.hpp): an experiment of type
// "acceptance" runs its acceptance's battery (acceptance_run.hpp) on the daemon's loop through
// DaemonRunner::run_job, so that the queue's cancel, abort, pause, e-stop and recovery apply to
// it as to any experiment; every other type goes to DaemonRunner itself.
//
// The battery runs the recipe text stored with the acceptance when it was submitted (its hash
// is checked again), with the joint's record and the calibration version it was submitted with
// in the report's header. Each report record is stored as it completes (Store::
// add_acceptance_record, a transaction each), so that an abort keeps the finished measurements
// (the battery then ends ERROR) and a kill -9 leaves the partial report of an `interrupted`
// acceptance. The stream is told each record ({"type": "acceptance", "id", "record"}) and each
// change of state ({"type": "acceptance", "id", "state", "verdict"}).
//
// The experiment's end: PASS and MARGINAL are `completed`, FAIL `failed` (the reasons in its
// message), ERROR `tripped` when a test tripped the rig (the queue pauses), `cancelled` when it
// was aborted, `failed` otherwise.

#include <functional>
#include <string>

#include "daemon/acceptance/recipe.hpp"
#include "daemon/engine/daemon_runner.hpp"
#include "db/store.hpp"

namespace jointrig::acceptance {

class AcceptanceRunner final : public ExperimentRunner {
 public:
  struct Options {
    std::string profile_toml;  ///< the daemon's profile's text (for the identified model)
    std::string software_version;
    /// Sends one JSON text message to every stream client (may be empty).
    std::function<void(const std::string&)> publish;
    TestLookup lookup;  ///< empty: find_test
  };

  AcceptanceRunner(db::Store& store, DaemonRunner& daemon, Options options);

  RunSetup prepare(const db::ExperimentRecord& experiment) override;
  ExperimentOutcome run(const db::ExperimentRecord& experiment, const RunContext& context) override;

 private:
  void publish(const boost::json::object& message) const;

  db::Store& store_;
  DaemonRunner& daemon_;
  Options options_;
};

}  // namespace jointrig::acceptance
