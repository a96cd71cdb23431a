#pragma once
// The rows of the store as plain values. JSON columns hold text that the daemon produced; the
// store does not parse them. Times are UTC, ISO 8601 with milliseconds
// ("2026-01-31T12:00:00.000Z"), set by the database; empty when not yet set.

#include <cstdint>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <vector>

namespace jointrig::db {

/// queued -> running -> completed | failed | tripped | cancelled | interrupted, and
/// queued -> cancelled.
enum class ExperimentStatus { queued, running, completed, failed, tripped, cancelled, interrupted };

std::string_view to_string(ExperimentStatus s);
/// Throws std::invalid_argument for an unknown name.
ExperimentStatus parse_status(std::string_view name);
/// completed, failed, tripped, cancelled, interrupted.
bool is_final(ExperimentStatus s);

struct NewExperiment {
  std::string type;       ///< step, backdrive, frf, contact, ke_sweep, acceptance
  std::string plan_json;  ///< the validated plan
  std::string submitted_by;
  std::optional<std::int64_t> rerun_of;  ///< the experiment this one re-runs
};

struct ExperimentRecord {
  std::int64_t id = 0;
  std::string type;
  std::string plan_json;
  ExperimentStatus status = ExperimentStatus::queued;
  std::string submitted_by;
  std::string created_at;
  std::string started_at;
  std::string finished_at;
  std::optional<std::int64_t> queue_position;  ///< 0-based, set while queued
  std::optional<std::int64_t> rerun_of;
  std::string message;  ///< why it failed, tripped, was cancelled or interrupted
};

/// A page of the experiment list, newest first, and how many match the filter in all.
struct ExperimentFilter {
  std::optional<ExperimentStatus> status;
  std::optional<std::string> type;
  std::int64_t limit = 50;
  std::int64_t offset = 0;
};

struct ExperimentPage {
  std::vector<ExperimentRecord> items;
  std::int64_t total = 0;
};

struct NewRun {
  std::string gains_json;        ///< designed gains
  std::string profile_snapshot;  ///< the rig profile as used (TOML or JSON text)
  std::string software_version;
  std::uint64_t seed = 0;
  double period_s = 0.0;  ///< the run's own sample (control) period [s]; 0 while unknown
};

struct RunRecord {
  std::int64_t id = 0;
  std::int64_t experiment_id = 0;
  NewRun info;
  std::string started_at;
  std::string finished_at;
};

/// One chunk of one channel of one run: samples first_sample .. first_sample + data.size() - 1
/// at a period of period_s. Stored as a little-endian float64 blob.
struct SampleChunk {
  std::int64_t run_id = 0;
  std::string channel;
  std::int64_t chunk_index = 0;
  std::int64_t first_sample = 0;
  double period_s = 0.0;
  std::vector<double> data;
};

/// A window of a run's samples as Store::visit_samples hands it out: `count` consecutive samples
/// from sample index `first_sample`, one column per channel asked for, in the order asked. The
/// columns view the store's decoded chunk and are valid only during the visit.
struct SampleWindow {
  std::int64_t first_sample = 0;
  std::size_t count = 0;
  double period_s = 0.0;
  std::vector<std::span<const double>> columns;
};

/// A run's field-bus health (rt_core RigBusHealth): counts over the run (its end minus its start),
/// the bus state at its end and the worst during it, the error counters' maxima during it, and
/// the bus's load and bit rate.
struct RigHealthRecord {
  std::uint64_t periods = 0, complete_periods = 0;
  std::uint64_t frames_sent = 0, frames_received = 0;
  std::uint64_t missing_frames = 0, late_frames = 0;
  std::uint64_t send_failures = 0, error_frames = 0;
  std::string bus_state_end = "error_active";  ///< error_active, error_warning, ..., bus_off
  std::string bus_state_worst = "error_active";
  std::uint32_t tx_error_counter_max = 0, rx_error_counter_max = 0;
  double bus_load = 0.0;       ///< the fraction of bus time one period's frames take (0..1)
  double bitrate_bit_s = 0.0;  ///< nominal bit rate [bit/s]
  bool operator==(const RigHealthRecord&) const = default;
};

/// Timing statistics of one run [ns].
struct TimingRecord {
  std::uint64_t ticks = 0;
  std::uint64_t overruns = 0;
  std::int64_t latency_p50_ns = 0, latency_p99_ns = 0, latency_p999_ns = 0, latency_max_ns = 0;
  std::int64_t compute_p50_ns = 0, compute_p99_ns = 0, compute_p999_ns = 0, compute_max_ns = 0;
  std::uint64_t recorded_frames = 0;          ///< frames the recorder stored (one per sample)
  std::uint64_t dropped_frames = 0;           ///< frames the tick dropped on a full recorder queue
  std::optional<RigHealthRecord> rig_health;  ///< none: a rig without a bus
  bool operator==(const TimingRecord&) const = default;
};

struct TripRecord {
  std::int64_t run_id = 0;
  std::string reason;  ///< rt_core to_string(TripReason)
  std::uint64_t tick = 0;
  double value = 0.0;  ///< the offending value
  std::string time;    ///< set by the store
};

/// What a run left behind, written with its experiment's final state by Store::finish_run.
struct RunResults {
  std::string metrics_json;            ///< empty: none
  std::optional<TimingRecord> timing;  ///< none: not written
  std::optional<TripRecord> trip;      ///< none: no trip (its run_id is the run's)
};

struct Event {
  std::int64_t id = 0;
  std::string time;
  std::string kind;  ///< "submitted", "started", "transition", "trip", "recovery", ...
  std::optional<std::int64_t> experiment_id;
  std::string message;
};

/// An access token as callers see it: never its hash, never its secret.
struct TokenRecord {
  std::string name;
  std::string role;  ///< viewer, operator or admin
  std::string created_at;
  std::string revoked_at;  ///< empty while active
  bool operator==(const TokenRecord&) const = default;
};

// --- joints and their acceptances (issue 14) ------------------------------------------------

/// A joint's record as created or changed; the serial is its key and never changes.
struct JointFields {
  std::string variant;
  std::string profile;  ///< the nominal rig profile's name
  std::string firmware_version;
};

struct JointRecord {
  std::string serial;
  JointFields fields;
  std::string created_at;
  std::string created_by;
};

/// One calibration of a joint's torque sensor. Dates are "YYYY-MM-DD".
struct CalibrationFields {
  std::string sensor_serial;
  std::string calibrated_on;
  std::string due_on;
  double scale = 1.0;      ///< sensor gain [1]
  double offset_Nm = 0.0;  ///< sensor offset [N m]
};

/// A stored calibration: version 1..n of its joint, never changed once written.
struct CalibrationRecord {
  std::string serial;
  std::int64_t version = 0;
  CalibrationFields fields;
  std::string created_at;
  std::string created_by;
};

/// What an acceptance is submitted with (its experiment is written in the same transaction).
struct NewAcceptance {
  std::string serial;
  std::int64_t calibration_version = 0;
  std::string recipe_name;
  std::string recipe_version;
  std::string recipe_hash;  ///< SHA-256 of recipe_text
  std::string recipe_text;  ///< the recipe file's bytes as submitted
};

/// A stored acceptance with its experiment's state and times.
struct AcceptanceRecord {
  std::int64_t id = 0;
  std::int64_t experiment_id = 0;
  NewAcceptance submitted;
  ExperimentStatus status = ExperimentStatus::queued;  ///< its experiment's
  std::string message;                                 ///< its experiment's
  std::string submitted_at, started_at, finished_at;   ///< its experiment's
  std::string verdict;  ///< "pass", "marginal", "fail", "error"; empty until the verdict record
  std::int64_t n_pass = 0, n_marginal = 0, n_fail = 0;  ///< measurement records by verdict
  std::int64_t n_error = 0;                             ///< test_error records
  std::int64_t records = 0;                             ///< report records stored
};

}  // namespace jointrig::db
