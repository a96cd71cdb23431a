#pragma once
// The SQLite store: experiments and their queue, runs, chunked samples, metrics, timing
// statistics, trips, an event log and a few settings.
//
// Connection model (WAL: one writer, many readers):
// - One writer connection, behind the writer mutex, does every write: the recorder's chunks and
//   the scheduler's states. Each write method is one RAII transaction (SQLite::Transaction,
//   rolled back unless committed), so it happens completely or not at all, and it has been
//   committed when it returns.
// - Reads run on read-only connections from a small pool (at most kMaxReaders, opened on
//   demand, each used by one thread at a time). Under WAL a reader sees the last committed
//   state and neither waits for the writer nor holds it up, so an API read or a sample export
//   never blocks the recorder. A read that needs two queries to agree runs them in one read
//   transaction. A reader that has to wait waits for a free pooled connection, not the writer.
// - A ":memory:" database exists only inside its one connection: there every read runs on the
//   writer, under the writer mutex.
// - The hot statements (chunk insert, experiment by id, token lookup and count) are prepared
//   once per connection and reset after each use (a statement left stepping would pin its
//   reader's snapshot).
// File databases use WAL with synchronous=NORMAL: a killed process loses at most the
// transaction it was in, never a committed one, and the file stays consistent. Opening runs
// PRAGMA quick_check and refuses a corrupt file. Every SQLite error leaves the store as a
// StoreError whose message begins with the database's path.
//
// The store does not keep a second daemon off its file (the token CLI opens it beside the
// daemon): jointrigd takes a DatabaseLock (db/database_lock.hpp) for that.
//
// Nothing here is ever called from the tick.

#include <SQLiteCpp/Database.h>
#include <SQLiteCpp/Exception.h>

#include <atomic>
#include <condition_variable>
#include <cstdint>
#include <functional>
#include <limits>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "db/errors.hpp"
#include "db/records.hpp"

namespace jointrig::db {

/// An SQLite error of the store, its message prefixed with "database <path>: ". It is an
/// SQLite::Exception (same error code), so callers that catch those still do.
class StoreError : public SQLite::Exception {
 public:
  StoreError(const std::string& path, const std::string& message, int code);
};

class Store {
 public:
  /// Read-only connections at most (each opened when first needed).
  static constexpr std::size_t kMaxReaders = 4;

  /// Opens (creating if needed), checks (PRAGMA quick_check: a corrupt file is refused with a
  /// StoreError naming the path) and migrates. `path` may be ":memory:".
  explicit Store(const std::string& path);
  ~Store();
  Store(const Store&) = delete;
  Store& operator=(const Store&) = delete;

  [[nodiscard]] const std::string& path() const { return path_; }

  [[nodiscard]] int schema_version();
  /// Grows with every row this store has inserted, changed or deleted (SQLite's total changes
  /// of its writer connection): an unchanged revision means unchanged data, so readers may cache
  /// what they derived from it. Other processes write only tokens.
  [[nodiscard]] std::int64_t revision();
  /// "wal" for files, "memory" for :memory:.
  [[nodiscard]] std::string journal_mode();
  /// PRAGMA integrity_check's answer ("ok" when sound).
  [[nodiscard]] std::string integrity_check();
  /// Bytes free to an unprivileged writer on the database's filesystem (statvfs); none for
  /// ":memory:".
  [[nodiscard]] std::optional<std::uint64_t> free_bytes() const;
  /// Pages in the database (PRAGMA page_count on the writer).
  [[nodiscard]] std::int64_t page_count();
  /// For tests and fault campaigns: sets PRAGMA `name` = `value` on the writer. Only
  /// "max_page_count" (a database that cannot grow: "database or disk is full") and
  /// "query_only" (every write refused) are accepted (std::invalid_argument otherwise).
  void set_writer_pragma(std::string_view name, std::int64_t value);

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
  /// The ids of the queued experiments in queue order (the index only: no experiment rows).
  [[nodiscard]] std::vector<std::int64_t> queue_ids();
  /// The head of the queue, if any (one row, whatever the queue's length).
  [[nodiscard]] std::optional<ExperimentRecord> queue_head();
  /// How many experiments are queued.
  [[nodiscard]] std::int64_t count_queued();
  /// Experiment rows this store has read and decoded since it opened (every read above that
  /// returns ExperimentRecords): what a request costs, for tests that count work.
  [[nodiscard]] std::uint64_t experiment_rows_read() const {
    return experiment_rows_read_.load(std::memory_order_relaxed);
  }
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
  /// The end of a run, in one transaction: its metrics, timing and trip (those given), and its
  /// experiment running -> `to` with `message` if it is still running (an abort or a shutdown
  /// has written its own state; the results are written all the same). Returns whether the
  /// state was written.
  bool finish_run(std::int64_t experiment_id, std::int64_t run_id, const RunResults& results,
                  ExperimentStatus to, const std::string& message);

  /// Writes chunks in one transaction (all or none).
  void write_chunks(const std::vector<SampleChunk>& chunks);
  /// The chunks of one channel in chunk order.
  [[nodiscard]] std::vector<SampleChunk> chunks(std::int64_t run_id, const std::string& channel);
  /// Visits the samples of `channels` of `run_id` one stored chunk at a time, in time order:
  /// the windows that hold samples first_sample .. last_sample (whole chunks: a window may
  /// begin before first_sample or end after last_sample). Each window is read and decoded on a
  /// read connection, which is returned to the pool before `visit` is called, so a slow
  /// consumer (a download) holds neither a connection nor the writer. `visit` returns false to
  /// stop. The channels' chunks must line up (the recorder writes them so); a StoreError names
  /// the channel that does not. A channel without samples gives no windows.
  void visit_samples(std::int64_t run_id, const std::vector<std::string>& channels,
                     const std::function<bool(const SampleWindow&)>& visit,
                     std::int64_t first_sample = 0,
                     std::int64_t last_sample = std::numeric_limits<std::int64_t>::max());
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

  // --- joints, calibrations and acceptances (issue 14) ----------------------------------------
  // Errors: NotFound naming the serial or the acceptance, Conflict naming what is in the way.
  /// Adds a joint. Conflict ("serial: ...") when the serial exists.
  void add_joint(const std::string& serial, const JointFields& fields,
                 const std::string& created_by);
  [[nodiscard]] std::optional<JointRecord> find_joint(const std::string& serial);
  /// Throws NotFound.
  [[nodiscard]] JointRecord joint(const std::string& serial);
  /// Every joint, by serial.
  [[nodiscard]] std::vector<JointRecord> joints();
  /// Replaces a joint's fields. NotFound.
  void update_joint(const std::string& serial, const JointFields& fields, const std::string& by);
  /// Deletes a joint and its calibrations. NotFound; Conflict while it has acceptances (the
  /// evidence is not deleted).
  void delete_joint(const std::string& serial, const std::string& by);
  /// Adds the joint's next calibration version (1 for the first); returns it. NotFound.
  CalibrationRecord add_calibration(const std::string& serial, const CalibrationFields& fields,
                                    const std::string& created_by);
  /// The joint's calibrations, version 1 first (empty for an unknown serial).
  [[nodiscard]] std::vector<CalibrationRecord> calibrations(const std::string& serial);
  /// The joint's newest calibration, if any.
  [[nodiscard]] std::optional<CalibrationRecord> latest_calibration(const std::string& serial);

  /// Inserts a queued experiment and its acceptance in one transaction; returns the
  /// acceptance's id (the experiment's is in its record). NotFound for an unknown serial.
  std::int64_t add_acceptance(const NewExperiment& experiment, const NewAcceptance& acceptance);
  /// Throws NotFound.
  [[nodiscard]] AcceptanceRecord acceptance(std::int64_t id);
  [[nodiscard]] std::optional<AcceptanceRecord> acceptance_of_experiment(std::int64_t experiment);
  /// Acceptances newest first, of one joint or (empty serial) of all, at most `limit`.
  [[nodiscard]] std::vector<AcceptanceRecord> acceptances(const std::string& serial,
                                                          std::int64_t limit = 1000);
  /// Stores the next report record of an acceptance (one transaction): the row, the counters
  /// (`kind` "measurement" with `verdict` pass/marginal/fail, "test_error"), and for `kind`
  /// "verdict" the acceptance's verdict. Returns the record's sequence number (0 first).
  std::int64_t add_acceptance_record(std::int64_t acceptance_id, const std::string& kind,
                                     const std::string& verdict, const std::string& record_json);
  /// The acceptance's records as stored (JSON text), in order; of one kind ("measurement", ...)
  /// when `kind` is not empty.
  [[nodiscard]] std::vector<std::string> acceptance_records(std::int64_t acceptance_id,
                                                            const std::string& kind = {});

 private:
  struct Connection;
  class ReadLease;
  template <class F>
  decltype(auto) guarded(F&& f);
  template <class F>
  decltype(auto) read(F&& f);
  template <class F>
  decltype(auto) write(F&& f);
  [[noreturn]] void corrupt(const std::string& what) const;

  std::string path_;
  bool memory_ = false;
  std::atomic<std::uint64_t> experiment_rows_read_{0};
  /// Counts the rows of `records` as read; returns them.
  template <class Records>
  Records counted(Records records) {
    experiment_rows_read_.fetch_add(records.size(), std::memory_order_relaxed);
    return records;
  }

  std::mutex write_mutex_;  // the writer's; taken by every read too for ":memory:"
  std::unique_ptr<Connection> writer_;

  std::mutex pool_mutex_;  // guards the two below
  std::condition_variable reader_free_;
  std::vector<std::unique_ptr<Connection>> idle_readers_;
  std::size_t readers_open_ = 0;
};

/// Encodes doubles as little-endian IEEE-754 float64 bytes, and back.
std::string encode_float64_le(const std::vector<double>& values);
std::vector<double> decode_float64_le(const void* bytes, std::size_t size);
/// The same into `values` (resized; its capacity is reused).
void decode_float64_le_into(const void* bytes, std::size_t size, std::vector<double>& values);

}  // namespace jointrig::db
