#pragma once
// The one loop that owns the rig, and the one tick that every driver runs.
//
// RtLoop::tick() is the whole tick, the same for the daemon's paced real-time thread, its fast
// mode and the plain offline loop of `jointrig run` (run_offline() below), so all of them give
// bit-identical samples for the same plan and seed:
//
//   rig.read() -> supervisor.check() -> the active run's controller (saturation-aware: it is
//   given the supervisor's current limit, rt_core/controllers/controller.hpp), or idle (zero, after
//   the end-of-run ramp) -> supervisor.limit() -> rig.write() -> record (the run's memory) and emit
//   (the TickSink: telemetry for the store, the live stream)
//
// Runs are prepared off the loop (controller, signals, recording buffers, the rig's run state),
// handed in whole through a lock-free queue (submit()), and handed back when they end
// (take_finished()), for their results and their destruction: the way ros2_control switches
// controllers. Every run ends through the same guard: the next tick is idle and ramps the last
// command to zero over the supervisor's ramp_time_s (at once when it is 0), whether the run
// completed, was aborted or tripped (a trip ramps in the supervisor itself).
//
// Between runs the loop keeps ticking with a zero command, so the supervisor watches the rig at
// every moment: a limit, a lost rig or an e-stop trips while idle too. After a trip has ramped
// to zero the loop calls rig.deactivate(), once per trip. To re-arm after an operator's reset,
// the control side parks the loop (park(): it stops touching the rig), activates the rig on its
// own thread, and unparks it with the reset (rearm()).
//
// Threads: tick() runs on one thread (the loop's); submit(), take_finished(), park(), rearm()
// and the state getters on one other, non-real-time control thread. Everything they share is an
// atomic or an SPSC queue. tick() is noexcept and allocates nothing, locks nothing, logs
// nothing: the only system calls are the rig's own I/O and, in fast mode only, the sink's wait
// for room (a simulated rig at normal priority with no deadline to keep).

#include <array>
#include <atomic>
#include <cstdint>
#include <memory>
#include <span>
#include <string>
#include <vector>

#include "rt_core/controllers/controller.hpp"
#include "rt_core/core/rig.hpp"
#include "rt_core/loop/recording.hpp"
#include "rt_core/loop/rt_thread.hpp"
#include "rt_core/loop/signals.hpp"
#include "rt_core/loop/spsc.hpp"
#include "rt_core/loop/supervisor.hpp"
#include "rt_core/loop/telemetry.hpp"

namespace jointrig {

/// The profiles of one run.
struct ExperimentSignals {
  Signal reference;             ///< the controller's "ref" (unit: Design::reference)
  Signal disturbance_Nm;        ///< the disturbance actuator's torque command tau_d [N m]
  Signal current_excitation_A;  ///< added to the controller's i_q^ref (identification) [A]
};

/// Everything one tick saw and commanded.
struct TickSample {
  std::uint64_t tick = 0;  ///< the run's sample index (first_sample + k), or the loop tick idle
  double t_s = 0.0;        ///< run time k Ts [s] (0 when idle)
  double reference = 0.0;
  double excitation_A = 0.0;
  Sensors sensors;
  Actuation command;  ///< what was written, after the supervisor's limit
};

/// Channels recorded every tick, in this order (the rig's ChannelSource appends its own).
inline constexpr std::array<std::string_view, 13> kTickChannels = {
    "t_s",           "ref",  "iq_excitation_A", "iq_ref_A",   "tau_d_cmd_Nm", "theta_m_rad",
    "omega_m_rad_s", "iq_A", "tau_s_Nm",        "a_l_rad_s2", "theta_l_rad",  "omega_l_rad_s",
    "tau_d_Nm"};

/// Channel names of a run on a rig with these extra channels (may be null).
std::vector<std::string> recording_channels(const ChannelSource* extra);

/// How a run ended.
struct LoopOutcome {
  enum class End : std::uint8_t { completed, tripped, rig_fault, aborted };
  End end = End::completed;
  std::uint64_t ticks = 0;         ///< ticks run
  TripRecord trip;                 ///< for tripped: the supervisor's record
  std::uint64_t lost_samples = 0;  ///< ticks the sink could not take (a full telemetry queue)
};

/// One run, prepared off the loop and handed to it whole. The control thread owns it; the loop
/// uses it between submit() and take_finished().
struct PreparedRun {
  PreparedRun(std::unique_ptr<Controller> controller, ExperimentSignals signals,
              std::uint64_t ticks)
      : controller(std::move(controller)), signals(std::move(signals)), ticks(ticks) {}

  std::unique_ptr<Controller> controller;  ///< runs at the rig's period
  ExperimentSignals signals;
  std::uint64_t ticks = 0;         ///< the run's length
  std::uint64_t first_sample = 0;  ///< sample index of the first tick within its experiment
  std::int64_t tag = 0;            ///< the experiment's id, for the sink
  bool instability_trip = true;    ///< the supervisor's growing-oscillation trip for this run
  std::unique_ptr<RigRunState> rig_state;  ///< swapped into the rig at the first tick
  Recording* recording = nullptr;          ///< the run's memory (recording_channels order), or null
  std::atomic<bool> abort{false};          ///< any thread: ends the run at the next tick

  // Written by the loop; read after take_finished().
  LoopOutcome outcome;
};

/// Where every tick's sample goes besides the run's memory (the daemon's recorder and live
/// stream). Called on the loop's thread; must be real-time safe.
class TickSink {
 public:
  virtual ~TickSink() = default;
  /// After rig.write(). `row` holds the run's recorded channels (recording_channels order);
  /// `run` is null and `row` empty on an idle tick. Returns false when the sample was lost (a
  /// full queue): the loop counts it against the run.
  virtual bool emit(const TickSample& sample, std::span<const double> row,
                    const PreparedRun* run) noexcept = 0;
  /// Fast mode only, before a run's tick: waits (sleeping, never spinning) until emit() will
  /// find room, or until `abort` is set. The default has nothing to wait for.
  virtual void wait_for_room(const std::atomic<bool>& abort) noexcept { (void)abort; }
};

class RtLoop {
 public:
  /// The loop's state, as the control thread sees it.
  enum class State : std::uint8_t { idle, running, tripped, parked };

  /// The rig must be configured and activated (or activated before unpark(), see start_parked());
  /// all three must outlive the loop. `sink` may be
  /// null. `fast`: runs tick as fast as possible (simulated rigs), idle ticks keep the pace.
  RtLoop(Rig& rig, Supervisor& supervisor, TickSink* sink, bool fast);

  // --- The tick: the loop's thread only. ---
  /// One tick at monotonic time now_ns (the tick clock offline). Returns what the driver
  /// should do next: go while a run is active, wait (for the next deadline) when idle.
  TickNext tick(std::int64_t now_ns) noexcept;
  /// As a TickFn for RtThread: calls tick(info.wake_ns), stops when request_stop() was called.
  TickNext operator()(const TickInfo& info) noexcept;

  // --- Control: one non-real-time thread. ---
  /// Hands a run to the loop; false if another is still pending. The run starts at the next
  /// tick, unless the rig is tripped or parked: then it ends at once, tripped, with no tick.
  bool submit(PreparedRun* run) noexcept;
  /// The next run that has ended, or null.
  PreparedRun* take_finished() noexcept;
  /// Asks the loop to stop touching the rig (no read or write) after the current tick. Only
  /// while no run is active. Returns when the loop has parked, or false after `timeout_s` of
  /// waiting (the loop is not ticking).
  bool park(double timeout_s);
  /// After park() and rig.activate(): clears the supervisor's latch at the next tick and lets
  /// the loop touch the rig again.
  void rearm() noexcept;
  /// Resumes a parked loop without a reset (the rig was not re-activated).
  void unpark() noexcept;
  /// Before the loop's thread starts: the loop begins parked, touching the rig only after
  /// unpark(). The control thread then activates the rig once the thread's real-time setup
  /// (mlockall, scheduling) is done, so that the first tick follows the enabling within a period:
  /// a CAN drive's heartbeat consumer (50 ms) otherwise timed out in the gap under load, and the
  /// idle rig tripped rig_fault at its second tick.
  void start_parked() noexcept;
  /// Makes operator() return TickNext::stop at the next tick.
  void request_stop() noexcept { stop_.store(true, std::memory_order_release); }

  [[nodiscard]] State state() const noexcept { return state_.load(std::memory_order_acquire); }
  /// Ticks since construction.
  [[nodiscard]] std::uint64_t ticks() const noexcept {
    return ticks_.load(std::memory_order_relaxed);
  }
  /// rig.deactivate() calls made by the loop (one per trip).
  [[nodiscard]] std::uint64_t deactivations() const noexcept {
    return deactivations_.load(std::memory_order_relaxed);
  }
  /// The live sample of the last tick is published to the sink; this is the run in progress.
  [[nodiscard]] std::uint64_t run_ticks_done() const noexcept {
    return run_k_.load(std::memory_order_relaxed);
  }
  [[nodiscard]] Rig& rig() noexcept { return rig_; }
  [[nodiscard]] bool fast() const noexcept { return fast_; }

 private:
  void begin(PreparedRun& run) noexcept;
  void finish(LoopOutcome::End end) noexcept;
  Actuation idle_command() noexcept;

  Rig& rig_;
  Supervisor& supervisor_;
  TickSink* sink_;
  const ChannelSource* extra_;
  bool fast_;
  std::uint32_t end_ramp_ticks_ = 1;

  SpscQueue<PreparedRun*, 2> inbox_;
  SpscQueue<PreparedRun*, 4> outbox_;
  std::atomic<bool> stop_{false};
  std::atomic<bool> park_requested_{false};
  std::atomic<bool> rearm_requested_{false};
  std::atomic<State> state_{State::idle};
  std::atomic<std::uint64_t> ticks_{0};
  std::atomic<std::uint64_t> deactivations_{0};
  std::atomic<std::uint64_t> run_k_{0};

  // The loop's thread only.
  PreparedRun* run_ = nullptr;
  std::uint64_t k_ = 0;
  bool rig_active_ = true;
  bool parked_ = false;
  Actuation last_command_;
  Actuation ramp_from_;
  std::uint32_t ramp_left_ = 0;
  Sensors sensors_;
  TickSample sample_;
  std::array<double, kMaxTelemetryChannels> row_{};
  std::size_t row_size_ = 0;
};

/// The plain loop of `jointrig run` and of tests: runs `run` to its end on `loop` (which must
/// be idle), one tick after another as fast as possible, on the tick clock (tick * Ts), on the
/// calling thread. Returns the run's outcome. Allocates nothing.
LoopOutcome run_offline(RtLoop& loop, PreparedRun& run) noexcept;

}  // namespace jointrig
