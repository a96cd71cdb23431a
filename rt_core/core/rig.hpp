#pragma once
// The only thing the tick talks to. Shaped like ros2_control hardware: configure() and
// activate() run outside the tick and may allocate and throw; read(), write(), deactivate() and
// begin_run() are real-time safe, never throw, and report a RigStatus where they can fail.
//
// One tick is: read() -> supervisor -> controller -> supervisor -> write()
// (rt_core/loop/rt_loop.hpp). A simulated rig advances its plant by one control period in write(),
// so its results depend only on the sequence of commands, never on wall-clock time.
//
// Lifecycle, as the daemon's one real-time loop drives it: configure() and activate() at start;
// then read()/write() every tick for the daemon's whole life (a zero command between runs);
// deactivate() on every trip (in the tick, after the ramp to zero) and at stop; activate() again,
// off the loop, when an operator resets a trip. A run may carry rig state prepared off the loop
// (prepare_run(), a simulated rig's fresh plant with the plan's settings), which the loop swaps in
// at the run's first tick (begin_run()) and hands back for destruction.

#include <cstdint>
#include <memory>
#include <span>
#include <string>
#include <string_view>

#include "rt_core/core/types.hpp"

namespace jointrig {

class ChannelSource;

/// One rig setting a plan asks for ("environment.Ke_Nm_rad" = 5000): meaningful to simulated
/// rigs (the keys of a profile's [sim] table); a hardware rig refuses every setting.
struct RigSetting {
  std::string key;
  enum class Kind : std::uint8_t { number, boolean, string } kind = Kind::number;
  double number = 0.0;
  bool boolean = false;
  std::string text;
};

/// What one run needs from the rig, prepared off the loop. Opaque to the loop.
class RigRunState {
 public:
  virtual ~RigRunState() = default;
  /// The seed of the run's noise (simulated rigs; 0 for hardware), stored with the run.
  [[nodiscard]] virtual std::uint64_t seed() const { return 0; }
};

/// A rig's field-bus health (a CAN rig's frames and error counters), read off the tick from the
/// rig's relaxed atomics. Counters are cumulative since configure(); a run's figures are the
/// difference between its end and its start. Rigs without a bus (the simulated rig) have none.
struct RigBusHealth {
  std::uint64_t periods = 0;           ///< bus periods the tick ran (read() calls)
  std::uint64_t complete_periods = 0;  ///< periods whose feedback was complete by its deadline
  std::uint64_t frames_sent = 0;
  std::uint64_t frames_received = 0;
  std::uint64_t missing_frames = 0;  ///< expected feedback frames absent at their deadline
  std::uint64_t late_frames = 0;     ///< feedback frames that came after their deadline
  std::uint64_t send_failures = 0;   ///< frames the transport refused (full queue, bus-off)
  std::uint64_t error_frames = 0;    ///< error frames received
  /// The bus state now: "error_active", "error_warning", "error_passive" or "bus_off" (static).
  std::string_view bus_state = "error_active";
  /// The worst bus state and largest transmit/receive error counters the tick saw since the last
  /// reset_bus_health_peaks() (or configure()).
  std::string_view worst_bus_state = "error_active";
  std::uint32_t tx_error_counter = 0, rx_error_counter = 0;  ///< now
  std::uint32_t tx_error_counter_max = 0, rx_error_counter_max = 0;
  double bus_load = 0.0;       ///< the fraction of bus time one period's frames take (0..1)
  double bitrate_bit_s = 0.0;  ///< the bus's nominal (arbitration) bit rate [bit/s]
};

class Rig {
 public:
  virtual ~Rig() = default;

  [[nodiscard]] virtual std::string_view name() const = 0;
  /// Opens devices or builds the model; may allocate. Throws std::runtime_error on failure.
  virtual void configure() = 0;
  /// Makes the rig ready to accept commands (drives enabled at zero, state reset); may allocate.
  /// Never called while the loop is touching the rig.
  virtual void activate() = 0;
  /// Commands zero and disables. Real-time safe; safe to call at any time.
  virtual void deactivate() noexcept = 0;

  /// The latest sample of every channel. Real-time safe.
  virtual RigStatus read(Sensors& out) noexcept = 0;
  /// Applies one tick's commands. Real-time safe.
  virtual RigStatus write(const Actuation& command) noexcept = 0;

  /// The control period this rig runs at [s].
  [[nodiscard]] virtual double period_s() const = 0;
  /// True for rigs that may run faster than real time (simulations).
  [[nodiscard]] virtual bool can_run_fast() const = 0;

  /// Channels beyond Sensors that this rig records every tick (a simulation's ground truth);
  /// null for none. The names are fixed for the rig's lifetime.
  [[nodiscard]] virtual const ChannelSource* channels() const { return nullptr; }

  /// Off the tick, any thread: fills `out` with the bus's health and returns true; false (and
  /// `out` untouched) for a rig without a bus. Relaxed atomic reads only.
  virtual bool bus_health(RigBusHealth& out) const noexcept {
    (void)out;
    return false;
  }
  /// Off the tick, at a run's start: restarts the worst bus state and the error counters' maxima
  /// (RigBusHealth::worst_bus_state, *_max) from the values now.
  virtual void reset_bus_health_peaks() noexcept {}

  /// Off the loop: the rig state one run needs with these settings. May allocate; throws
  /// std::invalid_argument naming "rig.<key>" for a setting the rig does not take. The default,
  /// a rig with nothing to prepare, refuses every setting and returns null.
  [[nodiscard]] virtual std::unique_ptr<RigRunState> prepare_run(
      std::span<const RigSetting> settings) const;
  /// On the loop, at a run's first tick, before its read(): takes `state` (null: keep going as
  /// is) and leaves in it what it replaced, to be destroyed off the loop. Real-time safe.
  virtual void begin_run(std::unique_ptr<RigRunState>& state) noexcept { (void)state; }
};

}  // namespace jointrig
