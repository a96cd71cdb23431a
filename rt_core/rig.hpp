#pragma once
// The only thing the tick talks to. Shaped like ros2_control hardware: configure() and
// activate() run outside the tick and may allocate and throw; read() and write() are real-time
// safe, never throw, and report a RigStatus.
//
// One tick is: read() -> supervisor -> controller -> supervisor -> write(). A simulated rig
// advances its plant by one control period in write(), so its results depend only on the
// sequence of commands, never on wall-clock time.

#include <string_view>

#include "rt_core/types.hpp"

namespace jointrig {

class Rig {
 public:
  virtual ~Rig() = default;

  [[nodiscard]] virtual std::string_view name() const = 0;
  /// Opens devices or builds the model; may allocate. Throws std::runtime_error on failure.
  virtual void configure() = 0;
  /// Makes the rig ready to accept commands (drives enabled, state reset); may allocate.
  virtual void activate() = 0;
  /// Commands zero and disables; safe to call at any time.
  virtual void deactivate() noexcept = 0;

  /// The latest sample of every channel. Real-time safe.
  virtual RigStatus read(Sensors& out) noexcept = 0;
  /// Applies one tick's commands. Real-time safe.
  virtual RigStatus write(const Actuation& command) noexcept = 0;

  /// The control period this rig runs at [s].
  [[nodiscard]] virtual double period_s() const = 0;
  /// True for rigs that may run faster than real time (simulations).
  [[nodiscard]] virtual bool can_run_fast() const = 0;
};

}  // namespace jointrig
