#pragma once
// The daemon's experiment runner. Each run of a plan (a fresh simulated rig, the plan's
// controller and profiles, exactly as `jointrig run` builds them: daemon/experiment_run.hpp)
// ticks on the pinned real-time thread under the daemon's one safety supervisor:
//
//   rig.read() -> supervisor.check() -> ExperimentTick::compute() -> supervisor.limit()
//   -> rig.write() -> record in memory -> telemetry frame (recorder) -> live sample (WebSocket)
//
// The in-memory recording feeds the metrics, computed by the same code as `jointrig run`; the
// telemetry frames become the stored samples. Everything the tick touches is allocated before
// the loop starts. The supervisor's latch outlives experiments: only reset() clears it.

#include <atomic>
#include <boost/json.hpp>
#include <functional>
#include <mutex>
#include <optional>
#include <string>
#include <vector>

#include "daemon/experiment_runner.hpp"
#include "rigs/profile.hpp"
#include "rt_core/rt_thread.hpp"
#include "rt_core/spsc.hpp"
#include "rt_core/supervisor.hpp"
#include "rt_core/types.hpp"

namespace jointrig {

/// One decimated sample for the live stream and the rig page.
struct LiveSample {
  std::int64_t experiment = 0;
  std::uint64_t tick = 0;  ///< sample index within the experiment
  double t_s = 0.0;        ///< experiment time [s]
  Sensors sensors;
  Actuation command;
};
using LiveQueue = SpscQueue<LiveSample, 8192>;

class DaemonRunner : public ExperimentRunner {
 public:
  struct Options {
    RigProfile profile;
    LoopConfig loop;              ///< period_s is taken from the profile
    double live_rate_hz = 250.0;  ///< rate of the decimated live stream (>= 200 Hz)
    std::string software_version;
    /// Sends one JSON text message to every WebSocket client (may be empty).
    std::function<void(const std::string&)> publish;
  };

  DaemonRunner(Options options, SafetySignals& signals);

  RunSetup prepare(const db::ExperimentRecord& experiment) override;
  ExperimentOutcome run(const db::ExperimentRecord& experiment, const RunContext& context) override;

  /// Supervisor state (API.md "Supervisor"); an e-stop while idle shows as tripped at once.
  [[nodiscard]] boost::json::object supervisor_json() const;
  /// Profile, live state, supervisor and timing (API.md "GET /rig").
  [[nodiscard]] boost::json::object rig_json() const;
  [[nodiscard]] bool tripped() const;
  /// Latches an e-stop: the running tick trips at its next check; idle, it shows at once.
  void estop();
  /// Clears the e-stop and the latch. Throws db::Conflict when nothing is tripped or while an
  /// experiment runs (it ends on a trip, so that can only be a race).
  void reset();
  [[nodiscard]] const RigProfile& profile() const { return options_.profile; }

 private:
  struct Session;
  void publish(const boost::json::value& v) const;
  void publish_live(std::int64_t experiment);

  Options options_;
  SafetySignals& signals_;
  Supervisor supervisor_;
  RtThread thread_;
  LiveQueue live_;
  std::uint64_t live_every_ = 1;

  mutable std::mutex mutex_;  // guards the fields below; never taken by the tick
  bool running_ = false;
  std::optional<LiveSample> last_live_;
  std::optional<TimingSummary> last_run_timing_;
  std::vector<std::string> warned_;
};

/// The profile as JSON (name, description, period_s, plant, limits).
boost::json::object profile_json(const RigProfile& profile);

}  // namespace jointrig
