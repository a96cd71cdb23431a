#pragma once
// The safety supervisor: runs inside the tick, before and after the controller.
//
//   status = rig.read(s); ok = supervisor.check(s, status, now_ns, tick);
//   command = ok ? controller.step(...) : Actuation{};   // the controller may be skipped
//   rig.write(supervisor.limit(command));                 // limit() is called every tick
//
// check() trips on, in this order of precedence when several hold in one tick:
//   estop        SafetySignals::estop is set (any thread may set it);
//   watchdog     during a run (between begin_run() and end_run()): SafetySignals::heartbeat
//                (bumped by the scheduler) has not changed for more than watchdog_timeout_s of
//                monotonic time (0 disables it);
//   rig_fault    rig.read() returned fault or not_active;
//   rig_lost     Sensors::sequence has not advanced (or read() returned stale) for stale_ticks
//                ticks in a row;
//   sensor_invalid  a required channel is not flagged valid, or a valid channel is not finite;
//   a limit      |i_q| > current_A, |tau_s| > torsion_torque_Nm, |omega_l| > load_velocity_rad_s,
//                theta_l outside [load_angle_min_rad, load_angle_max_rad], |tau_d| >
//                disturbance_torque_Nm (optional channels only when they are valid);
//   instability  a growing oscillation of tau_s (rt_core/loop/oscillation_detector.hpp).
// limit() trips on a non-finite command (command_invalid) and otherwise clamps i_q^ref to
// +-current_A and tau_d to +-disturbance_torque_Nm.
//
// A trip is latched: from the tick it happens in, limit() returns commands ramped to zero from
// the last command it passed: linearly over ramp_time_s, i.e. n = max(1, ceil(ramp_time_s / Ts))
// ticks, the trip tick's output being (1 - 1/n) of it. With ramp_time_s = 0 (the default) both
// commands are zero in the trip tick itself. The reason, the tick and the offending value are
// recorded and published to SafetySignals. Only reset() (or a bump of
// SafetySignals::reset_requests, applied at the next check()) clears it: nothing else does,
// starting another experiment included. A reset while e-stop is still set trips again at once.
//
// Everything here is noexcept and allocation-free except construction.

#include <atomic>
#include <cstdint>

#include "rt_core/core/limits.hpp"
#include "rt_core/core/types.hpp"
#include "rt_core/loop/oscillation_detector.hpp"

namespace jointrig {

enum class TripReason : std::uint8_t {
  none,
  estop,
  watchdog,
  rig_fault,
  rig_lost,
  sensor_invalid,
  current_limit,
  torsion_torque_limit,
  load_velocity_limit,
  load_angle_window,
  disturbance_torque_limit,
  instability,
  command_invalid,
};

/// "estop", "torsion_torque_limit", ... (stable names, stored in the database).
const char* to_string(TripReason reason) noexcept;

struct TripRecord {
  TripReason reason = TripReason::none;
  std::uint64_t tick = 0;  ///< tick of the trip (the run's sample index during a run)
  double value = 0.0;      ///< the offending value (SI) where there is one, else 0
};

/// The supervisor's link to other threads: atomics only.
struct SafetySignals {
  std::atomic<bool> estop{false};                ///< set by anyone, cleared by the operator
  std::atomic<std::uint64_t> heartbeat{0};       ///< bumped periodically by the scheduler
  std::atomic<std::uint32_t> reset_requests{0};  ///< bump to ask for a reset
  std::atomic<TripReason> trip_reason{TripReason::none};  ///< published by the tick
  std::atomic<std::uint64_t> trip_tick{0};                ///< published by the tick
  std::atomic<double> trip_value{0.0};                    ///< published by the tick (SI)

  /// The latched trip as the tick published it (reason none: not tripped). Any thread; the
  /// tick stores value and tick before the reason (release), so a reason read here comes with
  /// its own tick and value.
  [[nodiscard]] TripRecord trip() const noexcept;
};

struct SupervisorParams {
  Limits limits;
  double period_s = 125e-6;  ///< control period Ts [s]
  /// Channels that must be valid in every frame (OR of Channel bits).
  std::uint32_t required_channels = static_cast<std::uint32_t>(Channel::motor_angle) |
                                    static_cast<std::uint32_t>(Channel::motor_velocity) |
                                    static_cast<std::uint32_t>(Channel::current) |
                                    static_cast<std::uint32_t>(Channel::torsion_torque);
  std::uint32_t stale_ticks = 8;    ///< frames without a new sequence number before rig_lost
  double watchdog_timeout_s = 0.5;  ///< heartbeat silence before watchdog [s]; 0 = off
  double ramp_time_s = 0.0;         ///< ramp of the commands to zero after a trip [s]
  OscillationDetector::Params instability;

  /// Defaults for a rig: the instability hysteresis is 2 % of the torsion torque limit.
  static SupervisorParams for_limits(const Limits& limits, double period_s);
  /// Throws std::invalid_argument naming the field ("supervisor.ramp_time_s", "limits.*", ...).
  void validate() const;
};

class Supervisor {
 public:
  Supervisor(const SupervisorParams& params, SafetySignals& signals);

  /// Before the controller. Returns true when the controller may run (not tripped).
  bool check(const Sensors& s, RigStatus read_status, std::int64_t now_ns,
             std::uint64_t tick) noexcept;
  /// After the controller: the command to write (clamped, or ramping to zero when tripped).
  Actuation limit(const Actuation& command) noexcept;

  /// Clears the latch and every detector. Only from the tick's thread, or while it is stopped;
  /// other threads bump SafetySignals::reset_requests instead.
  void reset() noexcept;
  /// Starts a new run (a new rig session, whose frames count from anew): the detectors' history
  /// starts afresh, the instability trip is on or off for this run (a plan's
  /// `safety.instability_trip`), and the watchdog is armed; a latched trip stays latched. From
  /// the tick's thread (the loop calls it at a run's first tick).
  void begin_run(bool instability_trip) noexcept;
  /// The run has ended: the watchdog is disarmed (between runs nothing is commanded, and the
  /// scheduler's heartbeat belongs to a run). From the tick's thread.
  void end_run() noexcept { watchdog_armed_ = false; }
  /// rig.write() failed (fault, not active): trips rig_fault unless already tripped. Tick only.
  void write_failed(RigStatus status) noexcept;

  [[nodiscard]] bool tripped() const noexcept { return trip_.reason != TripReason::none; }
  /// Tripped, and limit() has ramped the commands to zero.
  [[nodiscard]] bool ramp_done() const noexcept { return tripped() && ramp_step_ >= ramp_ticks_; }
  [[nodiscard]] const TripRecord& trip() const noexcept { return trip_; }
  [[nodiscard]] const SupervisorParams& params() const noexcept { return params_; }

 private:
  void trip(TripReason reason, double value) noexcept;
  [[nodiscard]] TripReason check_limits(const Sensors& s, double& value) const noexcept;

  SupervisorParams params_;
  SafetySignals& signals_;
  OscillationDetector oscillation_;
  std::uint32_t ramp_ticks_ = 1;

  TripRecord trip_;
  std::uint64_t tick_ = 0;
  std::uint32_t seen_resets_ = 0;
  bool have_frame_ = false;
  std::uint64_t last_sequence_ = 0;
  std::uint32_t stale_count_ = 0;
  bool watchdog_armed_ = false;
  bool have_heartbeat_ = false;
  std::uint64_t last_heartbeat_ = 0;
  std::int64_t last_heartbeat_ns_ = 0;
  Actuation last_output_;
  Actuation ramp_from_;
  std::uint32_t ramp_step_ = 0;
};

}  // namespace jointrig
