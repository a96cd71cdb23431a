#pragma once
// The real-time side's figures as store records: what a runner returns in its ExperimentOutcome.

#include <boost/json/object.hpp>

#include "db/records.hpp"
#include "rt_core/supervisor.hpp"
#include "rt_core/timing_stats.hpp"

namespace jointrig {

/// One run's timing summary (TimingStats::report().run) as stored.
db::TimingRecord timing_record(const TimingSummary& t);

/// API.md's Timing: ticks, overruns, wake-up latency and compute time percentiles [us].
boost::json::object timing_json(const db::TimingRecord& t);

/// A supervisor trip as stored (run_id left 0: the scheduler fills it in).
db::TripRecord trip_record(const TripRecord& trip);

}  // namespace jointrig
