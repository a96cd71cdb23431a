#pragma once
// The one place that turns a rig kind into a Rig: the daemon and `jointrig run` name only this
// and rt_core/core/rig.hpp, never a concrete rig, so that a new rig (SocketCAN) plugs in here.
//
//   kind "sim"   the simulated rig of the profile's [sim] table (rigs/sim/sim_bench.hpp)
//   kind "can"   the CAN rig of the profile's [can] section on its bus (rigs/can/can_rig.hpp)
//   kind "can-emulated"  the same rig over a socket pair to in-process device emulators
//                (rigs/can/can_emulator.hpp) with the profile's [sim] plant behind them
//   others       registered with register_rig_kind() (tests register fakes)
//
// The rig comes back built, not configured: the loop's owner calls configure() and activate().

#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "rigs/profile/profile.hpp"
#include "rt_core/core/rig.hpp"

namespace jointrig {

struct RigOptions {
  std::string kind = "sim";  ///< "sim", or a kind given to register_rig_kind()
  /// SCHED_FIFO priority (1..99) of the rig's own threads: the in-process device emulators of
  /// kind "can-emulated", which must not starve behind normal threads while the loop waits for
  /// their frames (the daemon gives them the loop's priority less one); 0: normal priority.
  int emulator_priority = 0;
};

using RigMaker = std::function<std::unique_ptr<Rig>(const RigProfile&)>;

/// Makes the rig of `options.kind` for `profile`. Throws std::invalid_argument naming "rig"
/// for an unknown kind, or the bad field of the profile.
std::unique_ptr<Rig> make_rig(const RigProfile& profile, const RigOptions& options = {});

/// Adds (or replaces) a rig kind. Not thread-safe: call it before any make_rig().
void register_rig_kind(const std::string& kind, RigMaker maker);

/// The kinds make_rig() knows.
std::vector<std::string> rig_kinds();

/// The channels a run records on `options.kind` for `profile` (rt_core recording_channels()).
std::vector<std::string> rig_recording_channels(const RigProfile& profile,
                                                const RigOptions& options = {});

}  // namespace jointrig
