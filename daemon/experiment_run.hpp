#pragma once
// Runs a checked ExperimentPlan offline on the simulated rig of a profile, as fast as possible:
// for each run (one, or one per ke_sweep point) a fresh SimRig and controller, the tick of
// rt_core/experiment.hpp with the profile's limits, then the type's metrics.

#include <boost/json.hpp>
#include <filesystem>
#include <functional>
#include <vector>

#include "daemon/plan.hpp"
#include "rigs/sim_rig.hpp"
#include "rt_core/experiment.hpp"
#include "rt_core/recording.hpp"

namespace jointrig {

struct RunRecord {
  LoopOutcome outcome;
  Recording recording;
  KeSweepPoint point;  ///< for ke_sweep
};

struct ExperimentResult {
  std::vector<RunRecord> runs;
  boost::json::object metrics;
  /// A run ended before its duration (a limit or a rig fault) where that fails the experiment
  /// (every type but ke_sweep, whose unstable points are results).
  bool failed = false;
};

/// Runs the ticks of one run: the rig, the tick and the recording are prepared; it returns how
/// the run ended. The offline default is run_ticks() under a Supervisor with the profile's limits
/// on the tick clock (no watchdog); the daemon runs the same ticks on its real-time thread under
/// its own supervisor.
using TickRunner = std::function<LoopOutcome(SimRig& rig, ExperimentTick& tick, Recording& rec,
                                             std::uint64_t ticks)>;

/// What a run keeps in memory: every channel (`jointrig run` writes them all to samples.csv), or
/// only those its metrics read (the daemon streams every channel to its store instead: a 60 s run
/// at 8 kHz would otherwise hold 73 MB of samples twice).
enum class KeptChannels { all, metrics };

/// The recorded channels the metrics of `plan` read.
std::vector<std::string> metric_channels(const ExperimentPlan& plan, const Design& design);

/// Runs `plan` (check_plan() must have accepted it for `profile`) offline, as fast as possible.
ExperimentResult run_experiment(const ExperimentPlan& plan, const RigProfile& profile);
/// The same with the ticks of each run run by `runner`.
ExperimentResult run_experiment(const ExperimentPlan& plan, const RigProfile& profile,
                                const TickRunner& runner, KeptChannels kept = KeptChannels::all);

/// The JSON document `jointrig run` prints and writes as metrics.json.
boost::json::object result_document(const ExperimentPlan& plan, const RigProfile& profile,
                                    const ExperimentResult& result);

/// Writes the samples (the plan's channels, every decimation-th row; for ke_sweep a leading
/// "point" column) as CSV with a header line. Throws std::runtime_error on I/O failure.
void write_samples_csv(const std::filesystem::path& file, const ExperimentPlan& plan,
                       const RigProfile& profile, const ExperimentResult& result);

}  // namespace jointrig
