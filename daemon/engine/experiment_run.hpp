#pragma once
// Runs a checked ExperimentPlan: for each run (one, or one per ke_sweep point) the plan's
// controller and signals and the rig's run state (a simulated rig: a fresh plant with the plan's
// settings), prepared here and executed by a RunExecutor on the one tick of
// rt_core/loop/rt_loop.hpp; then the type's metrics. The offline executor (`jointrig run`, tests)
// runs the tick in a plain loop as fast as possible; the daemon's executes the same runs on its
// real-time loop, so both give bit-identical samples.

#include <boost/json.hpp>
#include <filesystem>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "daemon/plan/plan.hpp"
#include "rigs/rig_factory.hpp"
#include "rt_core/loop/recording.hpp"
#include "rt_core/loop/rt_loop.hpp"

namespace jointrig {

struct RunRecord {
  LoopOutcome outcome;
  Recording recording;
  KeSweepPoint point;  ///< for ke_sweep
};

/// The experiment's one verdict (web/API.md's Verdict), the same rule for every type: it fails
/// with one reason for each trip, run that ended early (rig fault, abort), record that does not
/// allow its metrics, unstable step or ke_sweep point, and failed expectation.
struct ExperimentResult {
  std::vector<RunRecord> runs;
  boost::json::object metrics;
  std::vector<std::string> reasons;  ///< why it failed; empty: passed
  boost::json::array expectations;   ///< web/API.md's Expectation, one per plan entry (and point)
  std::optional<TripRecord> trip;    ///< the first trip of its runs
  /// !reasons.empty(): `jointrig run` exits 1, the daemon's experiment is not `completed`.
  bool failed = false;
};

/// {"reason", "tick", "value"} of a trip (value null when not finite).
boost::json::object trip_json(const TripRecord& trip);
/// "tripped: torsion_torque_limit at tick 1234 (value 3.02)".
std::string trip_text(const TripRecord& trip);

/// Executes one prepared run on a rig's loop and returns when it has ended.
class RunExecutor {
 public:
  virtual ~RunExecutor() = default;
  /// The rig the runs are prepared for (its prepare_run(), channels() and period).
  [[nodiscard]] virtual const Rig& rig() const = 0;
  /// Runs `run` to its end; its outcome is in run.outcome.
  virtual void execute(PreparedRun& run) = 0;
};

/// The offline executor: a rig from the factory, configured and activated, the supervisor with
/// the profile's limits on the tick clock (no watchdog: there is no scheduler heartbeat
/// offline), and the plain loop run_offline().
class OfflineExecutor final : public RunExecutor {
 public:
  explicit OfflineExecutor(const RigProfile& profile, const RigOptions& rig = {});
  ~OfflineExecutor() override;
  OfflineExecutor(const OfflineExecutor&) = delete;
  OfflineExecutor& operator=(const OfflineExecutor&) = delete;

  [[nodiscard]] const Rig& rig() const override { return *rig_; }
  void execute(PreparedRun& run) override;

 private:
  std::unique_ptr<Rig> rig_;
  SafetySignals signals_;
  std::unique_ptr<Supervisor> supervisor_;
  std::unique_ptr<RtLoop> loop_;
};

/// What a run keeps in memory: every channel (`jointrig run` writes them all to samples.csv), or
/// only those its metrics read (the daemon streams every channel to its store instead: a 60 s run
/// at 8 kHz would otherwise hold 73 MB of samples twice).
enum class KeptChannels { all, metrics };

/// The recorded channels the metrics of `plan` read.
std::vector<std::string> metric_channels(const ExperimentPlan& plan, const Design& design);

/// The rig settings of one run of `plan`: its `rig` overrides, and a ke_sweep point's K_e.
std::vector<RigSetting> run_settings(const ExperimentPlan& plan, const KeSweepPoint* point);

/// Runs `plan` (check_plan() must have accepted it for `profile`) offline, as fast as possible.
ExperimentResult run_experiment(const ExperimentPlan& plan, const RigProfile& profile);
/// The same with each run executed by `executor`; `first_sample` and `tag` are set on each run
/// (the sample index of its first tick within the experiment, and `tag`).
ExperimentResult run_experiment(const ExperimentPlan& plan, const RigProfile& profile,
                                RunExecutor& executor, KeptChannels kept = KeptChannels::all,
                                std::int64_t tag = 0);
/// The JSON document `jointrig run` prints and writes as metrics.json: type, name, controller,
/// profile, period_s, duration_s, failed, verdict {passed, reasons}, expectations, trip (the
/// first, or null), warnings (empty offline), runs, channels, metrics.
boost::json::object result_document(const ExperimentPlan& plan, const RigProfile& profile,
                                    const ExperimentResult& result);

/// Writes the samples (the plan's channels, every decimation-th row; for ke_sweep a leading
/// "point" column) as CSV with a header line. Throws std::runtime_error on I/O failure.
void write_samples_csv(const std::filesystem::path& file, const ExperimentPlan& plan,
                       const RigProfile& profile, const ExperimentResult& result);

}  // namespace jointrig
