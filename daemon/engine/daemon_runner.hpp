#pragma once
// The daemon's experiment engine. It owns the rig (made by the rigs/ factory) and the one
// real-time loop (rt_core/loop/rt_loop.hpp) for the daemon's whole life: the rig is configured and
// activated at construction, the loop ticks on the pinned real-time thread from then on (a zero
// command between runs, under the supervisor), and the rig is deactivated at destruction and by
// the loop on every trip.
//
// An experiment is prepared here, off the loop (the plan's controller, signals, recording buffers
// and the rig's run state), exactly as `jointrig run` prepares it
// (daemon/engine/experiment_run.hpp), handed to the loop run by run (one per ke_sweep point) and
// handed back for its metrics:
//
//   rig.read() -> supervisor.check() -> the run's controller, or idle -> supervisor.limit()
//   -> rig.write() -> the run's memory (metrics), telemetry frame (recorder), live sample
//
// The supervisor's latch outlives experiments: only reset() clears it. What other threads see
// of the supervisor comes from SafetySignals' atomics, never from the supervisor itself.

#include <atomic>
#include <boost/json.hpp>
#include <chrono>
#include <functional>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <string_view>
#include <thread>
#include <vector>

#include "daemon/config/config.hpp"
#include "daemon/engine/experiment_run.hpp"
#include "daemon/engine/experiment_runner.hpp"
#include "rigs/can/rig_check.hpp"
#include "rigs/profile/profile.hpp"
#include "rigs/rig_factory.hpp"
#include "rt_core/core/types.hpp"
#include "rt_core/loop/rt_loop.hpp"
#include "rt_core/loop/rt_thread.hpp"
#include "rt_core/loop/spsc.hpp"
#include "rt_core/loop/supervisor.hpp"

namespace jointrig {

/// One decimated sample for the live stream and the rig page.
struct LiveSample {
  std::int64_t experiment = 0;  ///< 0 while idle
  std::uint64_t tick = 0;       ///< sample index within the experiment (loop tick while idle)
  double t_s = 0.0;             ///< experiment time [s]
  Sensors sensors;
  Actuation command;
};
using LiveQueue = SpscQueue<LiveSample, 8192>;

class DaemonRunner : public ExperimentRunner {
 public:
  struct Options {
    RigProfile profile;
    LoopConfig loop;              ///< period_s is taken from the rig
    double live_rate_hz = 250.0;  ///< rate of the decimated live stream (>= 200 Hz)
    std::string software_version;
    /// Sends one JSON text message to every WebSocket client (may be empty).
    std::function<void(const std::string&)> publish;
    RigOptions rig;                    ///< which rig the factory makes
    RtSetup rt_setup = RtSetup::warn;  ///< enforce: refuse to start without the RT setup
    double watchdog_timeout_s = 0.5;   ///< the scheduler heartbeat's timeout during runs [s]
  };

  /// Makes, configures and activates the rig and starts the loop. Throws std::runtime_error
  /// when the rig cannot be brought up, or (RtSetup::enforce) when the real-time setup failed.
  DaemonRunner(Options options, SafetySignals& signals);
  ~DaemonRunner() override;
  DaemonRunner(const DaemonRunner&) = delete;
  DaemonRunner& operator=(const DaemonRunner&) = delete;

  RunSetup prepare(const db::ExperimentRecord& experiment) override;
  ExperimentOutcome run(const db::ExperimentRecord& experiment, const RunContext& context) override;
  /// What runs an experiment that is not a plan (an acceptance battery) on the daemon's loop:
  /// each run handed to `executor` waits on the loop, beats ctx.alive and is aborted (ramped to
  /// zero by the loop) when ctx.stop is requested.
  using Job = std::function<ExperimentOutcome(RunExecutor& executor)>;
  /// The setup of a job's experiment (what the store keeps of its run): the profile snapshot,
  /// the software version, the rig's channels and period; no samples expected. Throws
  /// std::runtime_error while the rig is tripped.
  [[nodiscard]] RunSetup job_setup() const;
  /// Runs `job` as experiment `experiment` with what run() gives a plan: the "started" and
  /// "finished" queue events, the run's timing window, a trip published. The job's runs are not
  /// recorded in the store's samples (the job keeps its own evidence); their live samples are
  /// streamed. Exceptions of `job` propagate.
  ExperimentOutcome run_job(const db::ExperimentRecord& experiment, const RunContext& context,
                            const Job& job);

  /// Supervisor state (API.md "Supervisor"), from the atomics the tick publishes.
  [[nodiscard]] boost::json::object supervisor_json() const;
  /// Profile, live state, supervisor and timing (API.md "GET /rig").
  [[nodiscard]] boost::json::object rig_json() const;
  [[nodiscard]] bool tripped() const;
  /// Latches an e-stop: the loop trips at its next tick, running or idle. The lock-free latch is
  /// set first, before anything that can block; then this waits (at most `observe_bound`) until
  /// the loop's tick has latched the trip, and returns the trip as the tick recorded it (an
  /// earlier trip, if the loop was tripped already), or nullopt when the loop did not observe
  /// it in time (the latch stays set: the next tick that runs trips).
  std::optional<TripRecord> estop(
      std::chrono::microseconds observe_bound = std::chrono::milliseconds(100));
  /// Clears the e-stop and the latch, re-activating the rig. Throws db::Conflict when nothing is
  /// tripped or while an experiment runs.
  void reset();
  /// The bring-up check of a CAN rig (rigs/can/rig_check.hpp), between experiments. Identity,
  /// firmware and SDO reads are request/response exchanges the tick cannot make, so they run in
  /// a parked-loop window on this thread (no motion: zero-torque bus periods keep the drives fed);
  /// the current pulse is motion, so it is a run of the one loop, under the supervisor like any
  /// experiment (limits, stale sensors, e-stop within one tick). Throws db::Conflict while an
  /// experiment runs (and the experiment waits for a check that runs), when the rig is tripped or
  /// not a CAN rig; FieldError for options out of their bounds.
  RigCheckReport rig_check(const RigCheckOptions& options);
  [[nodiscard]] const RigProfile& profile() const { return options_.profile; }
  /// The rig the loop owns: "sim" or "can" (Rig::name()).
  [[nodiscard]] std::string_view rig_name() const { return rig_->name(); }
  /// The supervisor's atomics (for status lines).
  [[nodiscard]] const SafetySignals& safety() const { return signals_; }
  /// The loop, for tests and the benchmark (its counters and state).
  [[nodiscard]] const RtLoop& loop() const { return *loop_; }
  [[nodiscard]] const TimingStats& timing() const { return thread_->stats(); }

 private:
  class Sink;
  void publish(const boost::json::value& v) const;
  /// For the control thread's own bus periods while the loop is parked (enabling, reset, the
  /// check's identification): SCHED_FIFO just below the loop's and the in-process emulator's, so
  /// that the daemon's heartbeat keeps its period on a loaded machine. None in fast mode.
  [[nodiscard]] std::optional<ScopedRealtimePriority> control_priority() const;
  void service();  // the non-real-time side of the loop: live samples, timing messages
  void drain_live();
  /// The running experiment's progress from the latest live sample (API.md "Progress"); null
  /// before its first sample.
  [[nodiscard]] boost::json::value progress_json(std::int64_t experiment) const;
  /// A run's bus-health window (off the tick): the rig's counters at its start.
  struct BusWindow {
    bool has_bus = false;
    RigBusHealth start;
  };
  BusWindow begin_bus_window();
  /// The bus's health over the window; none for a rig without a bus.
  [[nodiscard]] std::optional<db::RigHealthRecord> end_bus_window(const BusWindow& w) const;

  Options options_;
  SafetySignals& signals_;
  std::unique_ptr<Rig> rig_;
  std::unique_ptr<Supervisor> supervisor_;
  std::unique_ptr<Sink> sink_;
  std::unique_ptr<RtLoop> loop_;
  std::unique_ptr<RtThread> thread_;
  LiveQueue live_;
  std::uint64_t live_every_ = 1;
  std::atomic<std::int64_t> running_experiment_{0};  // 0: none
  // The running experiment's length, for its progress (set by run(), read by service()).
  std::atomic<std::uint64_t> run_ticks_per_point_{0};
  std::atomic<std::uint64_t> run_points_{1};
  std::atomic<bool> stopping_{false};
  std::atomic<bool> checking_{false};  // rig_check() runs: run() waits for it
  std::thread service_;

  mutable std::mutex mutex_;  // guards the fields below; never taken by the tick
  std::optional<LiveSample> last_live_;
  std::optional<TimingSummary> last_run_timing_;
  std::optional<db::RigHealthRecord> last_run_rig_health_;  // the last run's bus (none: no bus)
};

/// The profile as JSON (name, description, period_s, plant, limits).
boost::json::object profile_json(const RigProfile& profile);

}  // namespace jointrig
