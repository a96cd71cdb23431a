#pragma once
// The experiment tick, shared by the offline run (`jointrig run`, tests) and the daemon's
// real-time loop:
//
//   rig.read() -> supervisor.check() -> ExperimentTick::compute(): profile(t), controller.step()
//   -> supervisor.limit() -> rig.write() -> record / telemetry
//
// compute() is noexcept and allocation-free; the signals and the controller are built outside
// the tick and handed over whole. t = tick * Ts: results depend on the tick count, not on time.

#include <array>
#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

#include "rt_core/controller.hpp"
#include "rt_core/limits.hpp"
#include "rt_core/recording.hpp"
#include "rt_core/rig.hpp"
#include "rt_core/signals.hpp"
#include "rt_core/supervisor.hpp"

namespace jointrig {

/// The profiles of one experiment.
struct ExperimentSignals {
  Signal reference;             ///< the controller's "ref" (unit: Design::reference)
  Signal disturbance_Nm;        ///< the disturbance actuator's torque command tau_d [N m]
  Signal current_excitation_A;  ///< added to the controller's i_q^ref (identification) [A]
};

/// Everything one tick saw and commanded: fixed size, for recording and telemetry queues.
struct TickSample {
  std::uint64_t tick = 0;
  double t_s = 0.0;
  double reference = 0.0;
  double excitation_A = 0.0;
  Sensors sensors;
  Actuation command;
};

/// Channels recorded every tick, in this order (a rig's ChannelSource appends its own).
inline constexpr std::array<std::string_view, 13> kTickChannels = {
    "t_s",           "ref",  "iq_excitation_A", "iq_ref_A",   "tau_d_cmd_Nm", "theta_m_rad",
    "omega_m_rad_s", "iq_A", "tau_s_Nm",        "a_l_rad_s2", "theta_l_rad",  "omega_l_rad_s",
    "tau_d_Nm"};

class ExperimentTick {
 public:
  /// Both must outlive the tick; the controller runs at its own period_s().
  ExperimentTick(Controller& controller, const ExperimentSignals& signals)
      : controller_(controller), signals_(signals) {}

  /// This tick's command for the sensors just read. Real-time safe.
  Actuation compute(const Sensors& s, std::uint64_t tick, TickSample& sample) noexcept;

  [[nodiscard]] double period_s() const { return controller_.period_s(); }

 private:
  Controller& controller_;
  const ExperimentSignals& signals_;
};

/// Channel names of a recording made with `extra` (may be null).
std::vector<std::string> recording_channels(const ChannelSource* extra);

/// Appends one tick to `rec` (made with recording_channels(extra)). Real-time safe.
bool record_tick(Recording& rec, const TickSample& sample, const ChannelSource* extra) noexcept;

/// How an offline run ended.
struct LoopOutcome {
  enum class End : std::uint8_t { completed, tripped, rig_fault };
  End end = End::completed;
  std::uint64_t ticks = 0;  ///< ticks run
  TripRecord trip;          ///< for tripped: the supervisor's record
};

/// The offline loop, up to `ticks` ticks as fast as possible, each one as the real-time loop
/// runs it: rig.read() -> supervisor.check() -> compute() -> supervisor.limit() -> rig.write()
/// -> record. The supervisor's clock is the tick count (tick * Ts), so runs do not depend on
/// time; give it no watchdog (there is no scheduler heartbeat offline). The run ends in the
/// tick the supervisor trips (after writing its zero command), or at the first rig fault (a stale
/// frame is left to the supervisor).
/// Without a supervisor (null), commands go to the rig unchecked.
LoopOutcome run_ticks(Rig& rig, ExperimentTick& tick, Recording& rec, std::uint64_t ticks,
                      const ChannelSource* extra, Supervisor* supervisor) noexcept;

}  // namespace jointrig
