#pragma once
// The real-time side's figures as store records: what a runner returns in its ExperimentOutcome.

#include <boost/json/object.hpp>
#include <optional>

#include "db/records.hpp"
#include "rigs/profile/profile.hpp"
#include "rt_core/core/rig.hpp"
#include "rt_core/loop/supervisor.hpp"
#include "rt_core/loop/timing_stats.hpp"

namespace jointrig {

/// One run's timing summary (TimingStats::report().run) as stored.
db::TimingRecord timing_record(const TimingSummary& t);

/// API.md's Timing: ticks, overruns, wake-up latency and compute time percentiles [us], and the
/// bus's health (RigHealth, null for a rig without a bus).
boost::json::object timing_json(const db::TimingRecord& t);

/// A run's bus health from the rig's counters at its start and at its end: the counts over the
/// run, the bus state at the end, the worst state and error counters' maxima since the rig's
/// reset_bus_health_peaks() at the start.
db::RigHealthRecord rig_health_record(const RigBusHealth& start, const RigBusHealth& end);

/// API.md's RigHealth.
boost::json::object rig_health_json(const db::RigHealthRecord& h);

/// API.md's RigHealth of the bus since the daemon's start (the rig's configure()): its counters
/// now; no worst state or maxima (null: the rig keeps those per run).
boost::json::object rig_health_since_start_json(const RigBusHealth& now);

/// web/API.md's RunWarning "bus_degraded" when the run's bus lost or delayed feedback frames,
/// failed to send, saw error frames, or left error-active; nullopt for a clean bus.
std::optional<boost::json::object> rig_health_warning(const db::RigHealthRecord& h);

/// web/API.md's RunWarning "timing_degraded" when `t` crossed `limits` (more overruns than
/// warn_overruns, or a worst wake-up latency above warn_worst_wakeup_s); nullopt otherwise.
std::optional<boost::json::object> timing_warning(const TimingSummary& t,
                                                  const TimingThresholds& limits);

/// A supervisor trip as stored (run_id left 0: the scheduler fills it in).
db::TripRecord trip_record(const TripRecord& trip);

}  // namespace jointrig
