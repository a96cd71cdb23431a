#pragma once
// The SQLite store: experiments and their queue, runs, chunked samples, metrics, timing
// statistics, trips, an event log and a few settings. One connection, one writer: every method
// takes the store's mutex and does its work in one RAII transaction (SQLite::Transaction, rolled
// back unless committed), so a method either happens completely or not at all, and it has been
// committed when it returns. File databases use WAL with synchronous=NORMAL: a killed process
// loses at most the transaction it was in, never a committed one, and the file stays consistent.
//
// Nothing here is ever called from the tick.

#include <SQLiteCpp/Database.h>

#include <cstdint>
#include <mutex>
#include <optional>
#include <string>
#include <vector>

#include "db/errors.hpp"
#include "db/records.hpp"

namespace jointrig::db {

class Store {
 public:
  /// Opens (creating if needed) and migrates. `path` may be ":memory:".
  explicit Store(const std::string& path);

  [[nodiscard]] int schema_version();
  /// Grows with every row this store has inserted, changed or deleted (SQLite's total changes
  /// of its one connection): an unchanged revision means unchanged data, so readers may cache
  /// what they derived from it. Other processes write only tokens.
  [[nodiscard]] std::int64_t revision();
  /// "wal" for files, "memory" for :memory:.
  [[nodiscard]] std::string journal_mode();
  /// PRAGMA integrity_check's answer ("ok" when sound).
  [[nodiscard]] std::string integrity_check();

  // --- experiments and the queue -------------------------------------------------------------
  /// Inserts a queued experiment at the end of the queue; returns its id.
  std::int64_t add_experiment(const NewExperiment& e);
  /// Throws NotFound.
  [[nodiscard]] ExperimentRecord experiment(std::int64_t id);
  [[nodiscard]] std::optional<ExperimentRecord> find_experiment(std::int64_t id);
  /// All experiments, newest first, at most `limit`.
  [[nodiscard]] std::vector<ExperimentRecord> experiments(std::int64_t limit = 1000);
  /// The experiments matching `filter`, newest first, `limit` of them after `offset`, and the
  /// number matching in all (one consistent read).
  [[nodiscard]] ExperimentPage experiment_page(const ExperimentFilter& filter);
  /// Queued experiments in queue order.
  [[nodiscard]] std::vector<ExperimentRecord> queue();
  /// Experiments in `status`, oldest first.
  [[nodiscard]] std::vector<ExperimentRecord> with_status(ExperimentStatus status);

  /// Moves `id` from `from` to `to` if, and only if, it is in `from`; sets started_at when
  /// entering running, finished_at when entering a final state, removes it from the queue when
  /// it leaves queued, stores `message` and logs an event, all in one transaction.
  /// Returns false (and changes nothing) when the experiment is not in `from`.
  bool transition(std::int64_t id, ExperimentStatus from, ExperimentStatus to,
                  const std::string& message = {});
  /// queued -> running and a new run row, in one transaction. Returns the run id, or nullopt
  /// when the experiment was not queued.
  std::optional<std::int64_t> start_experiment(std::int64_t id, const NewRun& run);
  /// Rewrites the queue order: `ids` must be exactly the queued experiments (Conflict if not).
  void reorder_queue(const std::vector<std::int64_t>& ids);
  /// Every running experiment becomes interrupted (finished_at now, runs closed); returns them.
  std::vector<std::int64_t> interrupt_running(const std::string& message);

  // --- runs and their data -------------------------------------------------------------------
  [[nodiscard]] std::vector<RunRecord> runs(std::int64_t experiment_id);
  /// Throws NotFound.
  [[nodiscard]] RunRecord run(std::int64_t run_id);
  /// Replaces the description of a run (known once the experiment is prepared).
  void update_run(std::int64_t run_id, const NewRun& info);
  void finish_run(std::int64_t run_id);

  /// Writes chunks in one transaction (all or none).
  void write_chunks(const std::vector<SampleChunk>& chunks);
  /// The chunks of one channel in chunk order.
  [[nodiscard]] std::vector<SampleChunk> chunks(std::int64_t run_id, const std::string& channel);
  [[nodiscard]] std::vector<std::string> channels(std::int64_t run_id);

  void set_metrics(std::int64_t run_id, const std::string& metrics_json);
  [[nodiscard]] std::optional<std::string> metrics(std::int64_t run_id);
  void set_timing(std::int64_t run_id, const TimingRecord& t);
  [[nodiscard]] std::optional<TimingRecord> timing(std::int64_t run_id);
  void add_trip(const TripRecord& trip);
  [[nodiscard]] std::vector<TripRecord> trips(std::int64_t run_id);

  // --- event log and settings ----------------------------------------------------------------
  void log_event(const std::string& kind, const std::string& message,
                 std::optional<std::int64_t> experiment_id = {});
  /// Newest first.
  [[nodiscard]] std::vector<Event> events(std::int64_t limit = 100);
  void set_setting(const std::string& key, const std::string& value);
  [[nodiscard]] std::optional<std::string> setting(const std::string& key);

  // --- access tokens -------------------------------------------------------------------------
  // The store keeps the SHA-256 of each secret (32 bytes), never the secret; it never returns
  // hashes. Creating and revoking a token are logged as "token" events (name and role only).
  /// Adds an active token. Conflict if an active token has this name (a revoked one is
  /// replaced). Throws std::invalid_argument ("hash") unless the hash is 32 bytes.
  void add_token(const std::string& name, const std::string& role, const std::string& hash);
  /// All tokens, active and revoked, by name.
  [[nodiscard]] std::vector<TokenRecord> tokens();
  /// The active token with this hash, if any.
  [[nodiscard]] std::optional<TokenRecord> find_token_by_hash(const std::string& hash);
  /// Revokes the active token `name`; NotFound if there is none.
  void revoke_token(const std::string& name);
  [[nodiscard]] std::int64_t count_active_tokens();

 private:
  std::mutex mutex_;
  SQLite::Database db_;
};

/// Encodes doubles as little-endian IEEE-754 float64 bytes, and back.
std::string encode_float64_le(const std::vector<double>& values);
std::vector<double> decode_float64_le(const void* bytes, std::size_t size);

}  // namespace jointrig::db
