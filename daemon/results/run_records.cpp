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
  return {
      {"ticks", t.ticks},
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
        {"max", us(t.compute_max_ns)}}},
      {"rig_health", t.rig_health ? boost::json::value(rig_health_json(*t.rig_health)) : nullptr}};
}

db::RigHealthRecord rig_health_record(const RigBusHealth& start, const RigBusHealth& end) {
  // Counters only grow while the rig is configured; a smaller end (never expected) reads as 0.
  const auto over = [](std::uint64_t a, std::uint64_t b) { return b >= a ? b - a : 0; };
  db::RigHealthRecord r;
  r.periods = over(start.periods, end.periods);
  r.complete_periods = over(start.complete_periods, end.complete_periods);
  r.frames_sent = over(start.frames_sent, end.frames_sent);
  r.frames_received = over(start.frames_received, end.frames_received);
  r.missing_frames = over(start.missing_frames, end.missing_frames);
  r.late_frames = over(start.late_frames, end.late_frames);
  r.send_failures = over(start.send_failures, end.send_failures);
  r.error_frames = over(start.error_frames, end.error_frames);
  r.bus_state_end = std::string(end.bus_state);
  r.bus_state_worst = std::string(end.worst_bus_state);
  r.tx_error_counter_max = end.tx_error_counter_max;
  r.rx_error_counter_max = end.rx_error_counter_max;
  r.bus_load = end.bus_load;
  r.bitrate_bit_s = end.bitrate_bit_s;
  return r;
}

boost::json::object rig_health_json(const db::RigHealthRecord& h) {
  return {{"periods", h.periods},
          {"complete_periods", h.complete_periods},
          {"frames_sent", h.frames_sent},
          {"frames_received", h.frames_received},
          {"missing_frames", h.missing_frames},
          {"late_frames", h.late_frames},
          {"send_failures", h.send_failures},
          {"error_frames", h.error_frames},
          {"bus_state_end", h.bus_state_end},
          {"bus_state_worst", h.bus_state_worst},
          {"tx_error_counter_max", h.tx_error_counter_max},
          {"rx_error_counter_max", h.rx_error_counter_max},
          {"bus_load", h.bus_load},
          {"bitrate_bit_s", h.bitrate_bit_s}};
}

boost::json::object rig_health_since_start_json(const RigBusHealth& now) {
  boost::json::object o = rig_health_json(rig_health_record(RigBusHealth{}, now));
  o["bus_state_worst"] = nullptr;
  o["tx_error_counter_max"] = nullptr;
  o["rx_error_counter_max"] = nullptr;
  return o;
}

std::optional<boost::json::object> rig_health_warning(const db::RigHealthRecord& h) {
  const bool frames =
      h.missing_frames > 0 || h.late_frames > 0 || h.send_failures > 0 || h.error_frames > 0;
  const bool state = h.bus_state_worst != "error_active" || h.bus_state_end != "error_active";
  if (!frames && !state) return std::nullopt;
  char text[320];
  std::snprintf(text, sizeof text,
                "bus degraded: %llu missing and %llu late feedback frames, %llu send failures, "
                "%llu error frames over %llu periods; bus state worst %s, at the end %s",
                static_cast<unsigned long long>(h.missing_frames),
                static_cast<unsigned long long>(h.late_frames),
                static_cast<unsigned long long>(h.send_failures),
                static_cast<unsigned long long>(h.error_frames),
                static_cast<unsigned long long>(h.periods), h.bus_state_worst.c_str(),
                h.bus_state_end.c_str());
  return boost::json::object{{"code", "bus_degraded"},
                             {"message", text},
                             {"missing_frames", h.missing_frames},
                             {"late_frames", h.late_frames},
                             {"send_failures", h.send_failures},
                             {"error_frames", h.error_frames},
                             {"periods", h.periods},
                             {"bus_state_worst", h.bus_state_worst},
                             {"bus_state_end", h.bus_state_end}};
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
