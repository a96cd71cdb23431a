#pragma once
// The real-time side's figures as store records: what a runner returns in its ExperimentOutcome.

#include <boost/json/object.hpp>
#include <optional>

#include "db/records.hpp"
#include "rigs/profile/profile.hpp"
#include "rt_core/loop/supervisor.hpp"
#include "rt_core/loop/timing_stats.hpp"

namespace jointrig {

/// One run's timing summary (TimingStats::report().run) as stored.
db::TimingRecord timing_record(const TimingSummary& t);

/// API.md's Timing: ticks, overruns, wake-up latency and compute time percentiles [us].
boost::json::object timing_json(const db::TimingRecord& t);

/// web/API.md's RunWarning "timing_degraded" when `t` crossed `limits` (more overruns than
/// warn_overruns, or a worst wake-up latency above warn_worst_wakeup_s); nullopt otherwise.
std::optional<boost::json::object> timing_warning(const TimingSummary& t,
                                                  const TimingThresholds& limits);

/// A supervisor trip as stored (run_id left 0: the scheduler fills it in).
db::TripRecord trip_record(const TripRecord& trip);

}  // namespace jointrig
