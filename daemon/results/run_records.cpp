#include "daemon/results/run_records.hpp"

#include <cstdio>

namespace jointrig {

db::TimingRecord timing_record(const TimingSummary& t) {
  db::TimingRecord r;
  r.ticks = t.ticks;
  r.overruns = t.overruns;
  r.latency_p50_ns = t.wake_latency.p50_ns;
  r.latency_p99_ns = t.wake_latency.p99_ns;
  r.latency_p999_ns = t.wake_latency.p999_ns;
  r.latency_max_ns = t.wake_latency.max_ns;
  r.compute_p50_ns = t.compute.p50_ns;
  r.compute_p99_ns = t.compute.p99_ns;
  r.compute_p999_ns = t.compute.p999_ns;
  r.compute_max_ns = t.compute.max_ns;
  return r;
}

boost::json::object timing_json(const db::TimingRecord& t) {
  const auto us = [](std::int64_t ns) { return static_cast<double>(ns) * 1e-3; };
  return {{"ticks", t.ticks},
          {"overruns", t.overruns},
          {"wakeup_latency_us",
           {{"p50", us(t.latency_p50_ns)},
            {"p99", us(t.latency_p99_ns)},
            {"p999", us(t.latency_p999_ns)},
            {"max", us(t.latency_max_ns)}}},
          {"compute_us",
           {{"p50", us(t.compute_p50_ns)},
            {"p99", us(t.compute_p99_ns)},
            {"p999", us(t.compute_p999_ns)},
            {"max", us(t.compute_max_ns)}}}};
}

std::optional<boost::json::object> timing_warning(const TimingSummary& t,
                                                  const TimingThresholds& limits) {
  const double worst_s = static_cast<double>(t.wake_latency.max_ns) * 1e-9;
  const bool overruns = t.overruns > limits.warn_overruns;
  const bool late = worst_s > limits.warn_worst_wakeup_s;
  if (!overruns && !late) return std::nullopt;
  char text[256];
  std::snprintf(text, sizeof text,
                "timing degraded: %llu overruns (warn above %llu), worst wake-up %.3g ms (warn "
                "above %.3g ms)",
                static_cast<unsigned long long>(t.overruns),
                static_cast<unsigned long long>(limits.warn_overruns), worst_s * 1e3,
                limits.warn_worst_wakeup_s * 1e3);
  return boost::json::object{{"code", "timing_degraded"},
                             {"message", text},
                             {"overruns", t.overruns},
                             {"worst_wakeup_s", worst_s},
                             {"warn_overruns", limits.warn_overruns},
                             {"warn_worst_wakeup_s", limits.warn_worst_wakeup_s}};
}

db::TripRecord trip_record(const TripRecord& trip) {
  db::TripRecord r;
  r.reason = to_string(trip.reason);
  r.tick = trip.tick;
  r.value = trip.value;
  return r;
}

}  // namespace jointrig
