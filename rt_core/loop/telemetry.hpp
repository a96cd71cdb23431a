#pragma once
// Telemetry out of the tick: one fixed-size frame per tick holding every recorded channel, pushed
// into a bounded SPSC queue (a full queue drops and counts, never blocks) and drained by the
// recorder thread into the store. Which value sits at which index is agreed outside the tick:
// the experiment names its channels when its run begins (Recorder::begin_run).

#include <array>
#include <cstddef>
#include <cstdint>

#include "rt_core/loop/spsc.hpp"

namespace jointrig {

inline constexpr std::size_t kMaxTelemetryChannels = 24;

struct TelemetryFrame {
  std::uint64_t sample = 0;  ///< index of this sample within the run: 0, 1, 2, ...
  std::uint32_t count = 0;   ///< channels filled, values[0 .. count)
  std::array<double, kMaxTelemetryChannels> values{};
};

/// About 2 s of frames at 8 kHz; allocate it on the heap (it is 2.4 MB).
inline constexpr std::size_t kTelemetryQueueCapacity = 16384;
using TelemetryQueue = SpscQueue<TelemetryFrame, kTelemetryQueueCapacity>;

}  // namespace jointrig
