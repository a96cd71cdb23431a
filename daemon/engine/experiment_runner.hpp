#pragma once
// What the scheduler needs from the experiment engine. The scheduler owns the queue, the
// states and the store; a runner only prepares and runs one experiment at a time, in the
// scheduler's thread.
//
//   setup = runner.prepare(record)      design gains, build the plan's tick; may throw
//   outcome = runner.run(record, ctx)   blocks until the experiment ends or ctx.stop is set
//
// While run() waits for the real-time loop it must call ctx.alive() regularly (at least four
// times per watchdog timeout): that is the scheduler heartbeat the supervisor's watchdog sees.
// When ctx.stop is requested, run() ends the experiment promptly (commands ramped to zero) and
// returns; whatever it returns then, the state the scheduler already wrote (cancelled or
// interrupted) stands.

#include <atomic>
#include <cstdint>
#include <functional>
#include <optional>
#include <stop_token>
#include <string>
#include <vector>

#include "db/records.hpp"
#include "rt_core/loop/telemetry.hpp"

namespace jointrig {

struct RunSetup {
  db::NewRun run;                     ///< gains, profile snapshot, software version, seed
  std::vector<std::string> channels;  ///< telemetry channel names, in frame order
  double period_s = 0.0;              ///< sample period of the telemetry [s]
  /// Frames the run will record (ticks of all its points); 0 when unknown. The scheduler
  /// refuses the run when the database's filesystem cannot hold them.
  std::uint64_t expected_samples = 0;
};

struct RunContext {
  std::int64_t experiment_id = 0;
  std::int64_t run_id = 0;
  std::stop_token stop;                 ///< abort or shutdown requested
  TelemetryQueue* telemetry = nullptr;  ///< where the tick pushes frames (null: not recorded)
  std::function<void()> alive = [] {};  ///< heartbeat; call it while waiting
  /// Frames of this run the store has refused so far (null: not recorded). Nonzero means the
  /// samples cannot all be kept: the run will end failed whatever it returns, so a runner
  /// should stop it safely (commands ramped to zero) as soon as it sees this grow.
  const std::atomic<std::uint64_t>* unstored_samples = nullptr;
};

struct ExperimentOutcome {
  enum class Kind { completed, failed, tripped, cancelled };
  Kind kind = Kind::completed;
  std::string message;                     ///< why it failed, tripped or stopped
  std::optional<db::TripRecord> trip;      ///< for tripped (run_id is filled in by the scheduler)
  std::string metrics_json;                ///< empty: none
  std::optional<db::TimingRecord> timing;  ///< the run's timing statistics
};

class ExperimentRunner {
 public:
  virtual ~ExperimentRunner() = default;
  /// Outside the tick. Throws (any std::exception) when the experiment cannot be run; the
  /// experiment then fails with the exception's message.
  virtual RunSetup prepare(const db::ExperimentRecord& experiment) = 0;
  /// Runs a prepared experiment to its end. Exceptions count as a failure.
  virtual ExperimentOutcome run(const db::ExperimentRecord& experiment,
                                const RunContext& context) = 0;
};

}  // namespace jointrig
