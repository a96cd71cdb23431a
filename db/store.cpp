#include "db/store.hpp"

#include <SQLiteCpp/Statement.h>
#include <SQLiteCpp/Transaction.h>
#include <sqlite3.h>
#include <sys/statvfs.h>

#include <algorithm>
#include <bit>
#include <cerrno>
#include <cstring>
#include <filesystem>
#include <limits>
#include <stdexcept>
#include <unordered_map>

#include "db/schema.hpp"

namespace jointrig::db {

namespace {

constexpr const char* kNow = "strftime('%Y-%m-%dT%H:%M:%fZ', 'now')";

constexpr const char* kExperimentColumns =
    "id, type, plan, status, submitted_by, created_at, started_at, finished_at, queue_position, "
    "rerun_of, message";

std::string text(const SQLite::Column& c) {
  return c.isNull() ? std::string() : c.getString();
}

std::optional<std::int64_t> optional_int(const SQLite::Column& c) {
  if (c.isNull()) return std::nullopt;
  return c.getInt64();
}

ExperimentRecord read_experiment(SQLite::Statement& q) {
  ExperimentRecord r;
  r.id = q.getColumn(0).getInt64();
  r.type = text(q.getColumn(1));
  r.plan_json = text(q.getColumn(2));
  r.status = parse_status(text(q.getColumn(3)));
  r.submitted_by = text(q.getColumn(4));
  r.created_at = text(q.getColumn(5));
  r.started_at = text(q.getColumn(6));
  r.finished_at = text(q.getColumn(7));
  r.queue_position = optional_int(q.getColumn(8));
  r.rerun_of = optional_int(q.getColumn(9));
  r.message = text(q.getColumn(10));
  return r;
}

std::vector<ExperimentRecord> read_experiments(SQLite::Statement& q) {
  std::vector<ExperimentRecord> out;
  while (q.executeStep()) out.push_back(read_experiment(q));
  return out;
}

// Renumbers the queued experiments 0, 1, 2, ... keeping their order.
void compact_queue(SQLite::Database& db) {
  db.exec(
      "UPDATE experiments SET queue_position = (SELECT COUNT(*) FROM experiments AS e "
      "WHERE e.status = 'queued' AND (e.queue_position < experiments.queue_position OR "
      "(e.queue_position = experiments.queue_position AND e.id < experiments.id))) "
      "WHERE status = 'queued'");
}

void insert_event(SQLite::Database& db, const std::string& kind, const std::string& message,
                  std::optional<std::int64_t> experiment_id) {
  SQLite::Statement q(db, std::string("INSERT INTO events(time, kind, experiment_id, message) "
                                      "VALUES (") +
                              kNow + ", ?, ?, ?)");
  q.bind(1, kind);
  if (experiment_id) {
    q.bind(2, *experiment_id);
  } else {
    q.bind(2);
  }
  q.bind(3, message);
  q.exec();
}

}  // namespace

std::string_view to_string(ExperimentStatus s) {
  switch (s) {
    case ExperimentStatus::queued:
      return "queued";
    case ExperimentStatus::running:
      return "running";
    case ExperimentStatus::completed:
      return "completed";
    case ExperimentStatus::failed:
      return "failed";
    case ExperimentStatus::tripped:
      return "tripped";
    case ExperimentStatus::cancelled:
      return "cancelled";
    case ExperimentStatus::interrupted:
      return "interrupted";
  }
  return "unknown";
}

ExperimentStatus parse_status(std::string_view name) {
  for (const auto s :
       {ExperimentStatus::queued, ExperimentStatus::running, ExperimentStatus::completed,
        ExperimentStatus::failed, ExperimentStatus::tripped, ExperimentStatus::cancelled,
        ExperimentStatus::interrupted}) {
    if (to_string(s) == name) return s;
  }
  throw std::invalid_argument("status: unknown experiment status '" + std::string(name) + "'");
}

bool is_final(ExperimentStatus s) {
  return s != ExperimentStatus::queued && s != ExperimentStatus::running;
}

std::string encode_float64_le(const std::vector<double>& values) {
  std::string bytes(values.size() * sizeof(double), '\0');
  for (std::size_t i = 0; i < values.size(); ++i) {
    auto u = std::bit_cast<std::uint64_t>(values[i]);
    for (std::size_t b = 0; b < 8; ++b) {
      bytes[i * 8 + b] = static_cast<char>(static_cast<unsigned char>(u & 0xffu));
      u >>= 8;
    }
  }
  return bytes;
}

void decode_float64_le_into(const void* bytes, std::size_t size, std::vector<double>& values) {
  if (size % 8 != 0) throw std::runtime_error("samples.data: blob size is not a multiple of 8");
  const auto* p = static_cast<const unsigned char*>(bytes);
  values.resize(size / 8);
  for (std::size_t i = 0; i < values.size(); ++i) {
    std::uint64_t u = 0;
    for (std::size_t b = 0; b < 8; ++b) u |= static_cast<std::uint64_t>(p[i * 8 + b]) << (8 * b);
    values[i] = std::bit_cast<double>(u);
  }
}

std::vector<double> decode_float64_le(const void* bytes, std::size_t size) {
  std::vector<double> values;
  decode_float64_le_into(bytes, size, values);
  return values;
}

StoreError::StoreError(const std::string& path, const std::string& message, int code)
    : SQLite::Exception("database " + path + ": " + message, code) {}

// One SQLite connection and the hot statements prepared on it. Used by one thread at a time
// (the writer under the writer mutex, a reader while leased).
struct Store::Connection {
  SQLite::Database db;
  std::unordered_map<std::string_view, std::unique_ptr<SQLite::Statement>> statements;

  Connection(const std::string& path, int flags) : db(path, flags) { db.setBusyTimeout(5000); }

  // `sql` must be a string literal (it keys the cache). Reset before its next use.
  SQLite::Statement& cached(std::string_view sql) {
    auto& s = statements[sql];
    if (!s) s = std::make_unique<SQLite::Statement>(db, std::string(sql));
    return *s;
  }
};

namespace {

// Resets a cached statement when the scope ends, however it ends: a statement left stepping
// keeps its connection's read snapshot (and, on the writer, its transaction) open.
class Reuse {
 public:
  explicit Reuse(SQLite::Statement& s) : s_(s) { s_.tryReset(); }
  ~Reuse() { s_.tryReset(); }
  Reuse(const Reuse&) = delete;
  Reuse& operator=(const Reuse&) = delete;
  SQLite::Statement& operator*() const { return s_; }
  SQLite::Statement* operator->() const { return &s_; }

 private:
  SQLite::Statement& s_;
};

constexpr std::string_view kFindExperiment =
    "SELECT id, type, plan, status, submitted_by, created_at, started_at, finished_at, "
    "queue_position, rerun_of, message FROM experiments WHERE id = ?";
constexpr std::string_view kInsertChunk =
    "INSERT INTO samples(run_id, channel, chunk_index, first_sample, period_s, count, data) "
    "VALUES (?, ?, ?, ?, ?, ?, ?)";
constexpr std::string_view kFindToken =
    "SELECT name, role, created_at, revoked_at FROM tokens WHERE hash = ? AND revoked_at IS NULL";
constexpr std::string_view kCountTokens = "SELECT COUNT(*) FROM tokens WHERE revoked_at IS NULL";
// The first chunk at or after a chunk index that ends after a sample and begins by another.
constexpr std::string_view kNextChunk =
    "SELECT chunk_index, first_sample, period_s, count, data FROM samples WHERE run_id = ?1 AND "
    "channel = ?2 AND chunk_index >= ?3 AND first_sample + count > ?4 AND first_sample <= ?5 "
    "ORDER BY chunk_index LIMIT 1";
constexpr std::string_view kChunkAt =
    "SELECT chunk_index, first_sample, period_s, count, data FROM samples WHERE run_id = ? AND "
    "channel = ? AND chunk_index = ?";

}  // namespace

// A pooled read-only connection, returned to the pool when the lease ends.
class Store::ReadLease {
 public:
  explicit ReadLease(Store& store) : store_(store) {
    std::unique_lock lock(store_.pool_mutex_);
    store_.reader_free_.wait(
        lock, [&] { return !store_.idle_readers_.empty() || store_.readers_open_ < kMaxReaders; });
    if (!store_.idle_readers_.empty()) {
      connection_ = std::move(store_.idle_readers_.back());
      store_.idle_readers_.pop_back();
      return;
    }
    ++store_.readers_open_;
    lock.unlock();
    try {
      connection_ = std::make_unique<Connection>(store_.path_,
                                                 SQLite::OPEN_READONLY | SQLite::OPEN_FULLMUTEX);
    } catch (...) {
      lock.lock();
      --store_.readers_open_;
      store_.reader_free_.notify_one();
      throw;
    }
  }
  ~ReadLease() {
    {
      const std::lock_guard lock(store_.pool_mutex_);
      store_.idle_readers_.push_back(std::move(connection_));
    }
    store_.reader_free_.notify_one();
  }
  ReadLease(const ReadLease&) = delete;
  ReadLease& operator=(const ReadLease&) = delete;
  Connection& connection() { return *connection_; }

 private:
  Store& store_;
  std::unique_ptr<Connection> connection_;
};

template <class F>
decltype(auto) Store::guarded(F&& f) {
  try {
    return f();
  } catch (const StoreError&) {
    throw;
  } catch (const SQLite::Exception& e) {
    throw StoreError(path_, e.what(), e.getErrorCode());
  }
}

template <class F>
decltype(auto) Store::read(F&& f) {
  return guarded([&]() -> decltype(auto) {
    if (memory_) {
      const std::lock_guard lock(write_mutex_);
      return f(*writer_);
    }
    ReadLease lease(*this);
    return f(lease.connection());
  });
}

template <class F>
decltype(auto) Store::write(F&& f) {
  return guarded([&]() -> decltype(auto) {
    const std::lock_guard lock(write_mutex_);
    return f(*writer_);
  });
}

void Store::corrupt(const std::string& what) const {
  throw StoreError(path_, what, SQLITE_CORRUPT);
}

Store::Store(const std::string& path) : path_(path), memory_(path == ":memory:") {
  guarded([&] {
    writer_ = std::make_unique<Connection>(
        path, SQLite::OPEN_READWRITE | SQLite::OPEN_CREATE | SQLite::OPEN_FULLMUTEX);
    SQLite::Database& db = writer_->db;
    db.exec("PRAGMA foreign_keys = ON");
    // Before anything else reads the file: a corrupt page must not be met half-way through a
    // migration or an API read.
    std::string problems;
    try {
      SQLite::Statement check(db, "PRAGMA quick_check");
      while (check.executeStep()) {
        const std::string line = check.getColumn(0).getString();
        if (line == "ok") continue;
        if (!problems.empty()) problems += "; ";
        problems += line;
      }
    } catch (const SQLite::Exception& e) {
      problems = e.what();
    }
    if (!problems.empty()) {
      corrupt("the database is corrupt (PRAGMA quick_check: " + problems +
              "); restore it from a backup or move it aside");
    }
    if (!memory_) {
      const std::string mode = db.execAndGet("PRAGMA journal_mode = WAL").getString();
      if (mode != "wal") throw SQLite::Exception("cannot enable WAL (mode " + mode + ")");
      db.exec("PRAGMA synchronous = NORMAL");
    }
    migrate(db);
  });
}

Store::~Store() = default;

int Store::schema_version() {
  return read([](Connection& c) { return db::schema_version(c.db); });
}

std::string Store::journal_mode() {
  return write([](Connection& c) { return c.db.execAndGet("PRAGMA journal_mode").getString(); });
}

std::string Store::integrity_check() {
  return read([](Connection& c) { return c.db.execAndGet("PRAGMA integrity_check").getString(); });
}

std::optional<std::uint64_t> Store::free_bytes() const {
  if (memory_) return std::nullopt;
  std::filesystem::path dir = std::filesystem::absolute(path_).parent_path();
  struct statvfs fs {};
  if (::statvfs(dir.c_str(), &fs) != 0) {
    throw StoreError(path_,
                     "cannot read the free space of " + dir.string() + ": " + std::strerror(errno),
                     SQLITE_IOERR);
  }
  return static_cast<std::uint64_t>(fs.f_bavail) * static_cast<std::uint64_t>(fs.f_frsize);
}

std::int64_t Store::page_count() {
  return write([](Connection& c) { return c.db.execAndGet("PRAGMA page_count").getInt64(); });
}

void Store::set_writer_pragma(std::string_view name, std::int64_t value) {
  if (name != "max_page_count" && name != "query_only") {
    throw std::invalid_argument("name: only max_page_count and query_only may be set");
  }
  write([&](Connection& c) {
    c.db.exec("PRAGMA " + std::string(name) + " = " + std::to_string(value));
  });
}

std::int64_t Store::add_experiment(const NewExperiment& e) {
  return write([&](Connection& c) {
    SQLite::Database& db = c.db;
    SQLite::Transaction tx(db);
    SQLite::Statement q(db, std::string("INSERT INTO experiments(type, plan, status, "
                                        "submitted_by, created_at, queue_position, rerun_of) "
                                        "VALUES (?, ?, 'queued', ?, ") +
                                kNow +
                                ", (SELECT COALESCE(MAX(queue_position) + 1, 0) FROM "
                                "experiments WHERE status = 'queued'), ?)");
    q.bind(1, e.type);
    q.bind(2, e.plan_json);
    q.bind(3, e.submitted_by);
    if (e.rerun_of) {
      q.bind(4, *e.rerun_of);
    } else {
      q.bind(4);
    }
    q.exec();
    const std::int64_t id = db.getLastInsertRowid();
    insert_event(db, "submitted",
                 e.type + (e.rerun_of ? " (re-run of " + std::to_string(*e.rerun_of) + ")" : ""),
                 id);
    tx.commit();
    return id;
  });
}

std::optional<ExperimentRecord> Store::find_experiment(std::int64_t id) {
  return read([&](Connection& c) -> std::optional<ExperimentRecord> {
    const Reuse q(c.cached(kFindExperiment));
    q->bind(1, id);
    if (!q->executeStep()) return std::nullopt;
    experiment_rows_read_.fetch_add(1, std::memory_order_relaxed);
    return read_experiment(*q);
  });
}

std::int64_t Store::revision() {
  return sqlite3_total_changes64(writer_->db.getHandle());
}

ExperimentRecord Store::experiment(std::int64_t id) {
  auto r = find_experiment(id);
  if (!r) throw NotFound("experiment " + std::to_string(id) + " does not exist");
  return *r;
}

std::vector<ExperimentRecord> Store::experiments(std::int64_t limit) {
  return read([&](Connection& c) {
    SQLite::Statement q(c.db, std::string("SELECT ") + kExperimentColumns +
                                  " FROM experiments ORDER BY id DESC LIMIT ?");
    q.bind(1, limit);
    return counted(read_experiments(q));
  });
}

ExperimentPage Store::experiment_page(const ExperimentFilter& f) {
  return read([&](Connection& c) {
    const std::string where =
        " FROM experiments WHERE (?1 IS NULL OR status = ?1) AND "
        "(?2 IS NULL OR type = ?2)";
    const auto bind_filter = [&](SQLite::Statement& q) {
      if (f.status) q.bind(1, std::string(to_string(*f.status)));
      if (f.type) q.bind(2, *f.type);
    };
    // One read transaction: the count and the page see the same snapshot.
    SQLite::Transaction snapshot(c.db);
    SQLite::Statement count(c.db, "SELECT COUNT(*)" + where);
    bind_filter(count);
    ExperimentPage page;
    if (count.executeStep()) page.total = count.getColumn(0).getInt64();
    SQLite::Statement q(c.db, std::string("SELECT ") + kExperimentColumns + where +
                                  " ORDER BY id DESC LIMIT ?3 OFFSET ?4");
    bind_filter(q);
    q.bind(3, f.limit);
    q.bind(4, f.offset);
    page.items = counted(read_experiments(q));
    snapshot.commit();
    return page;
  });
}

std::vector<ExperimentRecord> Store::queue() {
  return read([&](Connection& c) {
    SQLite::Statement q(c.db, std::string("SELECT ") + kExperimentColumns +
                                  " FROM experiments WHERE status = 'queued' "
                                  "ORDER BY queue_position, id");
    return counted(read_experiments(q));
  });
}

std::vector<std::int64_t> Store::queue_ids() {
  return read([&](Connection& c) {
    SQLite::Statement q(c.db,
                        "SELECT id FROM experiments WHERE status = 'queued' "
                        "ORDER BY queue_position, id");
    std::vector<std::int64_t> ids;
    while (q.executeStep()) ids.push_back(q.getColumn(0).getInt64());
    return ids;
  });
}

std::optional<ExperimentRecord> Store::queue_head() {
  return read([&](Connection& c) -> std::optional<ExperimentRecord> {
    SQLite::Statement q(c.db, std::string("SELECT ") + kExperimentColumns +
                                  " FROM experiments WHERE status = 'queued' "
                                  "ORDER BY queue_position, id LIMIT 1");
    if (!q.executeStep()) return std::nullopt;
    experiment_rows_read_.fetch_add(1, std::memory_order_relaxed);
    return read_experiment(q);
  });
}

std::int64_t Store::count_queued() {
  return read([&](Connection& c) {
    SQLite::Statement q(c.db, "SELECT COUNT(*) FROM experiments WHERE status = 'queued'");
    q.executeStep();
    return q.getColumn(0).getInt64();
  });
}

std::vector<ExperimentRecord> Store::with_status(ExperimentStatus status) {
  return read([&](Connection& c) {
    SQLite::Statement q(c.db, std::string("SELECT ") + kExperimentColumns +
                                  " FROM experiments WHERE status = ? ORDER BY id");
    q.bind(1, std::string(to_string(status)));
    return counted(read_experiments(q));
  });
}

namespace {

// The UPDATE of one transition, inside the caller's transaction. Returns false if not in `from`.
bool apply_transition(SQLite::Database& db, std::int64_t id, ExperimentStatus from,
                      ExperimentStatus to, const std::string& message) {
  SQLite::Statement q(db,
                      std::string("UPDATE experiments SET status = ?1, message = ?2, "
                                  "started_at = CASE WHEN ?1 = 'running' THEN ") +
                          kNow + " ELSE started_at END, finished_at = CASE WHEN ?3 THEN " + kNow +
                          " ELSE finished_at END, queue_position = CASE WHEN ?1 = 'queued' THEN "
                          "queue_position ELSE NULL END WHERE id = ?4 AND status = ?5");
  q.bind(1, std::string(to_string(to)));
  q.bind(2, message);
  q.bind(3, is_final(to) ? 1 : 0);
  q.bind(4, id);
  q.bind(5, std::string(to_string(from)));
  if (q.exec() == 0) return false;
  if (from == ExperimentStatus::queued) compact_queue(db);
  if (is_final(to)) {
    SQLite::Statement close(db, std::string("UPDATE runs SET finished_at = ") + kNow +
                                    " WHERE experiment_id = ? AND finished_at IS NULL");
    close.bind(1, id);
    close.exec();
  }
  std::string what = std::string(to_string(from)) + " -> " + std::string(to_string(to));
  if (!message.empty()) what += ": " + message;
  insert_event(db, "transition", what, id);
  return true;
}

void insert_metrics(SQLite::Database& db, std::int64_t run_id, const std::string& metrics_json) {
  SQLite::Statement q(db, "INSERT OR REPLACE INTO metrics(run_id, metrics) VALUES (?, ?)");
  q.bind(1, run_id);
  q.bind(2, metrics_json);
  q.exec();
}

void insert_timing(SQLite::Database& db, std::int64_t run_id, const TimingRecord& t) {
  SQLite::Statement q(db,
                      "INSERT OR REPLACE INTO timing(run_id, ticks, overruns, latency_p50_ns, "
                      "latency_p99_ns, latency_p999_ns, latency_max_ns, compute_p50_ns, "
                      "compute_p99_ns, compute_p999_ns, compute_max_ns, recorded_frames, "
                      "dropped_frames) VALUES (?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?)");
  q.bind(1, run_id);
  q.bind(2, static_cast<std::int64_t>(t.ticks));
  q.bind(3, static_cast<std::int64_t>(t.overruns));
  const std::int64_t values[] = {t.latency_p50_ns,  t.latency_p99_ns, t.latency_p999_ns,
                                 t.latency_max_ns,  t.compute_p50_ns, t.compute_p99_ns,
                                 t.compute_p999_ns, t.compute_max_ns};
  for (int i = 0; i < 8; ++i) q.bind(4 + i, values[i]);
  q.bind(12, static_cast<std::int64_t>(t.recorded_frames));
  q.bind(13, static_cast<std::int64_t>(t.dropped_frames));
  q.exec();
  SQLite::Statement del(db, "DELETE FROM rig_health WHERE run_id = ?");
  del.bind(1, run_id);
  del.exec();
  if (!t.rig_health) return;
  const RigHealthRecord& h = *t.rig_health;
  SQLite::Statement hq(db,
                       "INSERT INTO rig_health(run_id, periods, complete_periods, frames_sent, "
                       "frames_received, missing_frames, late_frames, send_failures, error_frames, "
                       "bus_state_end, bus_state_worst, tx_error_counter_max, "
                       "rx_error_counter_max, bus_load, bitrate_bit_s) "
                       "VALUES (?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?)");
  hq.bind(1, run_id);
  const std::uint64_t counts[] = {h.periods,         h.complete_periods, h.frames_sent,
                                  h.frames_received, h.missing_frames,   h.late_frames,
                                  h.send_failures,   h.error_frames};
  for (int i = 0; i < 8; ++i) hq.bind(2 + i, static_cast<std::int64_t>(counts[i]));
  hq.bind(10, h.bus_state_end);
  hq.bind(11, h.bus_state_worst);
  hq.bind(12, static_cast<std::int64_t>(h.tx_error_counter_max));
  hq.bind(13, static_cast<std::int64_t>(h.rx_error_counter_max));
  hq.bind(14, h.bus_load);
  hq.bind(15, h.bitrate_bit_s);
  hq.exec();
}

void insert_trip(SQLite::Database& db, const TripRecord& trip) {
  SQLite::Statement q(db, std::string("INSERT INTO trips(run_id, reason, tick, value, time) "
                                      "VALUES (?, ?, ?, ?, ") +
                              kNow + ")");
  q.bind(1, trip.run_id);
  q.bind(2, trip.reason);
  q.bind(3, static_cast<std::int64_t>(trip.tick));
  q.bind(4, trip.value);
  q.exec();
  std::optional<std::int64_t> experiment;
  {
    SQLite::Statement e(db, "SELECT experiment_id FROM runs WHERE id = ?");
    e.bind(1, trip.run_id);
    if (e.executeStep()) experiment = e.getColumn(0).getInt64();
  }
  insert_event(db, "trip",
               trip.reason + " at tick " + std::to_string(trip.tick) + " (value " +
                   std::to_string(trip.value) + ")",
               experiment);
}

}  // namespace

bool Store::transition(std::int64_t id, ExperimentStatus from, ExperimentStatus to,
                       const std::string& message) {
  return write([&](Connection& c) {
    SQLite::Transaction tx(c.db);
    if (!apply_transition(c.db, id, from, to, message)) return false;
    tx.commit();
    return true;
  });
}

std::optional<std::int64_t> Store::start_experiment(std::int64_t id, const NewRun& run) {
  return write([&](Connection& c) -> std::optional<std::int64_t> {
    SQLite::Database& db = c.db;
    SQLite::Transaction tx(db);
    if (!apply_transition(db, id, ExperimentStatus::queued, ExperimentStatus::running, {})) {
      return std::nullopt;
    }
    SQLite::Statement q(db, std::string("INSERT INTO runs(experiment_id, gains, profile, "
                                        "software_version, seed, period_s, started_at) VALUES "
                                        "(?, ?, ?, ?, ?, ?, ") +
                                kNow + ")");
    q.bind(1, id);
    q.bind(2, run.gains_json);
    q.bind(3, run.profile_snapshot);
    q.bind(4, run.software_version);
    q.bind(5, static_cast<std::int64_t>(run.seed));
    if (run.period_s > 0.0) {
      q.bind(6, run.period_s);
    } else {
      q.bind(6);
    }
    q.exec();
    const std::int64_t run_id = db.getLastInsertRowid();
    tx.commit();
    return run_id;
  });
}

void Store::reorder_queue(const std::vector<std::int64_t>& ids) {
  write([&](Connection& c) {
    SQLite::Database& db = c.db;
    SQLite::Transaction tx(db);
    std::vector<std::int64_t> queued;
    {
      SQLite::Statement q(db, "SELECT id FROM experiments WHERE status = 'queued'");
      while (q.executeStep()) queued.push_back(q.getColumn(0).getInt64());
    }
    std::vector<std::int64_t> wanted = ids;
    std::sort(queued.begin(), queued.end());
    std::sort(wanted.begin(), wanted.end());
    if (queued != wanted) throw Conflict("queue order must list exactly the queued experiments");
    SQLite::Statement q(db, "UPDATE experiments SET queue_position = ? WHERE id = ?");
    for (std::size_t i = 0; i < ids.size(); ++i) {
      q.bind(1, static_cast<std::int64_t>(i));
      q.bind(2, ids[i]);
      q.exec();
      q.reset();
    }
    insert_event(db, "queue", "queue reordered", std::nullopt);
    tx.commit();
  });
}

std::vector<std::int64_t> Store::interrupt_running(const std::string& message) {
  return write([&](Connection& c) {
    SQLite::Transaction tx(c.db);
    std::vector<std::int64_t> ids;
    {
      SQLite::Statement q(c.db, "SELECT id FROM experiments WHERE status = 'running' ORDER BY id");
      while (q.executeStep()) ids.push_back(q.getColumn(0).getInt64());
    }
    for (const auto id : ids) {
      apply_transition(c.db, id, ExperimentStatus::running, ExperimentStatus::interrupted, message);
    }
    tx.commit();
    return ids;
  });
}

namespace {
RunRecord read_run(SQLite::Statement& q) {
  RunRecord r;
  r.id = q.getColumn(0).getInt64();
  r.experiment_id = q.getColumn(1).getInt64();
  r.info.gains_json = text(q.getColumn(2));
  r.info.profile_snapshot = text(q.getColumn(3));
  r.info.software_version = text(q.getColumn(4));
  r.info.seed = static_cast<std::uint64_t>(q.getColumn(5).getInt64());
  r.started_at = text(q.getColumn(6));
  r.finished_at = text(q.getColumn(7));
  r.info.period_s = q.getColumn(8).isNull() ? 0.0 : q.getColumn(8).getDouble();
  return r;
}
constexpr const char* kRunColumns =
    "id, experiment_id, gains, profile, software_version, seed, started_at, finished_at, "
    "period_s";
}  // namespace

std::vector<RunRecord> Store::runs(std::int64_t experiment_id) {
  return read([&](Connection& c) {
    SQLite::Statement q(c.db, std::string("SELECT ") + kRunColumns +
                                  " FROM runs WHERE experiment_id = ? ORDER BY id");
    q.bind(1, experiment_id);
    std::vector<RunRecord> out;
    while (q.executeStep()) out.push_back(read_run(q));
    return out;
  });
}

RunRecord Store::run(std::int64_t run_id) {
  return read([&](Connection& c) {
    SQLite::Statement q(c.db, std::string("SELECT ") + kRunColumns + " FROM runs WHERE id = ?");
    q.bind(1, run_id);
    if (!q.executeStep()) throw NotFound("run " + std::to_string(run_id) + " does not exist");
    return read_run(q);
  });
}

void Store::update_run(std::int64_t run_id, const NewRun& info) {
  write([&](Connection& c) {
    SQLite::Statement q(c.db,
                        "UPDATE runs SET gains = ?, profile = ?, software_version = ?, seed = ?, "
                        "period_s = ? WHERE id = ?");
    q.bind(1, info.gains_json);
    q.bind(2, info.profile_snapshot);
    q.bind(3, info.software_version);
    q.bind(4, static_cast<std::int64_t>(info.seed));
    if (info.period_s > 0.0) {
      q.bind(5, info.period_s);
    } else {
      q.bind(5);
    }
    q.bind(6, run_id);
    if (q.exec() == 0) throw NotFound("run " + std::to_string(run_id) + " does not exist");
  });
}

bool Store::finish_run(std::int64_t experiment_id, std::int64_t run_id, const RunResults& results,
                       ExperimentStatus to, const std::string& message) {
  return write([&](Connection& c) {
    SQLite::Transaction tx(c.db);
    if (!results.metrics_json.empty()) insert_metrics(c.db, run_id, results.metrics_json);
    if (results.timing) insert_timing(c.db, run_id, *results.timing);
    if (results.trip) {
      TripRecord trip = *results.trip;
      trip.run_id = run_id;
      insert_trip(c.db, trip);
    }
    const bool written =
        apply_transition(c.db, experiment_id, ExperimentStatus::running, to, message);
    tx.commit();
    return written;
  });
}

void Store::write_chunks(const std::vector<SampleChunk>& chunks) {
  write([&](Connection& c) {
    SQLite::Transaction tx(c.db);
    const Reuse q(c.cached(kInsertChunk));
    std::string blob;
    for (const SampleChunk& chunk : chunks) {
      blob = encode_float64_le(chunk.data);
      q->bind(1, chunk.run_id);
      q->bind(2, chunk.channel);
      q->bind(3, chunk.chunk_index);
      q->bind(4, chunk.first_sample);
      q->bind(5, chunk.period_s);
      q->bind(6, static_cast<std::int64_t>(chunk.data.size()));
      q->bindNoCopy(7, blob.data(), static_cast<int>(blob.size()));
      q->exec();
      q->reset();
    }
    tx.commit();
  });
}

namespace {
// One row of kNextChunk / kChunkAt / the chunks() query, decoded into `c`. Returns false when
// the blob does not hold `count` float64 values.
bool read_chunk(SQLite::Statement& q, SampleChunk& c) {
  c.chunk_index = q.getColumn(0).getInt64();
  c.first_sample = q.getColumn(1).getInt64();
  c.period_s = q.getColumn(2).getDouble();
  const SQLite::Column data = q.getColumn(4);
  const auto bytes = static_cast<std::size_t>(data.getBytes());
  if (bytes % 8 != 0) return false;
  decode_float64_le_into(data.getBlob(), bytes, c.data);
  return static_cast<std::int64_t>(c.data.size()) == q.getColumn(3).getInt64();
}
}  // namespace

std::vector<SampleChunk> Store::chunks(std::int64_t run_id, const std::string& channel) {
  return read([&](Connection& c) {
    SQLite::Statement q(c.db,
                        "SELECT chunk_index, first_sample, period_s, count, data FROM samples "
                        "WHERE run_id = ? AND channel = ? ORDER BY chunk_index");
    q.bind(1, run_id);
    q.bind(2, channel);
    std::vector<SampleChunk> out;
    while (q.executeStep()) {
      SampleChunk chunk;
      chunk.run_id = run_id;
      chunk.channel = channel;
      if (!read_chunk(q, chunk)) {
        corrupt("samples: chunk " + std::to_string(chunk.chunk_index) + " of " + channel +
                " holds a different number of samples than its count");
      }
      out.push_back(std::move(chunk));
    }
    return out;
  });
}

void Store::visit_samples(std::int64_t run_id, const std::vector<std::string>& channels,
                          const std::function<bool(const SampleWindow&)>& visit,
                          std::int64_t first_sample, std::int64_t last_sample) {
  if (channels.empty()) return;
  std::vector<SampleChunk> chunks(channels.size());
  SampleWindow window;
  window.columns.resize(channels.size());
  std::int64_t next_index = 0;
  std::int64_t from = first_sample;
  for (;;) {
    // One window per lease: the connection goes back to the pool before the visit.
    const bool found = read([&](Connection& c) {
      SQLite::Transaction snapshot(c.db);  // the channels' chunks from one snapshot
      {
        const Reuse q(c.cached(kNextChunk));
        q->bind(1, run_id);
        q->bind(2, channels[0]);
        q->bind(3, next_index);
        q->bind(4, from);
        q->bind(5, last_sample);
        if (!q->executeStep()) return false;
        if (!read_chunk(*q, chunks[0])) {
          corrupt("samples: chunk " + std::to_string(chunks[0].chunk_index) + " of " + channels[0] +
                  " of run " + std::to_string(run_id) +
                  " holds a different number of samples than its count");
        }
      }
      for (std::size_t k = 1; k < channels.size(); ++k) {
        const Reuse q(c.cached(kChunkAt));
        q->bind(1, run_id);
        q->bind(2, channels[k]);
        q->bind(3, chunks[0].chunk_index);
        if (!q->executeStep() || !read_chunk(*q, chunks[k]) ||
            chunks[k].first_sample != chunks[0].first_sample ||
            chunks[k].data.size() != chunks[0].data.size()) {
          corrupt("samples: chunk " + std::to_string(chunks[0].chunk_index) + " of run " +
                  std::to_string(run_id) + ": channel " + channels[k] + " does not line up with " +
                  channels[0]);
        }
      }
      snapshot.commit();
      return true;
    });
    if (!found) return;
    window.first_sample = chunks[0].first_sample;
    window.count = chunks[0].data.size();
    window.period_s = chunks[0].period_s;
    for (std::size_t k = 0; k < channels.size(); ++k) window.columns[k] = chunks[k].data;
    if (!visit(window)) return;
    next_index = chunks[0].chunk_index + 1;
    from = std::numeric_limits<std::int64_t>::min();
  }
}

std::vector<std::string> Store::channels(std::int64_t run_id) {
  return read([&](Connection& c) {
    SQLite::Statement q(c.db,
                        "SELECT DISTINCT channel FROM samples WHERE run_id = ? ORDER BY channel");
    q.bind(1, run_id);
    std::vector<std::string> out;
    while (q.executeStep()) out.push_back(q.getColumn(0).getString());
    return out;
  });
}

void Store::set_metrics(std::int64_t run_id, const std::string& metrics_json) {
  write([&](Connection& c) { insert_metrics(c.db, run_id, metrics_json); });
}

std::optional<std::string> Store::metrics(std::int64_t run_id) {
  return read([&](Connection& c) -> std::optional<std::string> {
    SQLite::Statement q(c.db, "SELECT metrics FROM metrics WHERE run_id = ?");
    q.bind(1, run_id);
    if (!q.executeStep()) return std::nullopt;
    return q.getColumn(0).getString();
  });
}

void Store::set_timing(std::int64_t run_id, const TimingRecord& t) {
  write([&](Connection& c) { insert_timing(c.db, run_id, t); });
}

std::optional<TimingRecord> Store::timing(std::int64_t run_id) {
  return read([&](Connection& c) -> std::optional<TimingRecord> {
    SQLite::Statement q(c.db,
                        "SELECT ticks, overruns, latency_p50_ns, latency_p99_ns, "
                        "latency_p999_ns, latency_max_ns, compute_p50_ns, compute_p99_ns, "
                        "compute_p999_ns, compute_max_ns, recorded_frames, dropped_frames FROM "
                        "timing WHERE run_id = ?");
    q.bind(1, run_id);
    if (!q.executeStep()) return std::nullopt;
    TimingRecord t;
    t.ticks = static_cast<std::uint64_t>(q.getColumn(0).getInt64());
    t.overruns = static_cast<std::uint64_t>(q.getColumn(1).getInt64());
    std::int64_t* fields[] = {&t.latency_p50_ns,  &t.latency_p99_ns, &t.latency_p999_ns,
                              &t.latency_max_ns,  &t.compute_p50_ns, &t.compute_p99_ns,
                              &t.compute_p999_ns, &t.compute_max_ns};
    for (int i = 0; i < 8; ++i) *fields[i] = q.getColumn(2 + i).getInt64();
    t.recorded_frames = static_cast<std::uint64_t>(q.getColumn(10).getInt64());
    t.dropped_frames = static_cast<std::uint64_t>(q.getColumn(11).getInt64());
    SQLite::Statement hq(c.db,
                         "SELECT periods, complete_periods, frames_sent, frames_received, "
                         "missing_frames, late_frames, send_failures, error_frames, bus_state_end, "
                         "bus_state_worst, tx_error_counter_max, rx_error_counter_max, bus_load, "
                         "bitrate_bit_s FROM rig_health WHERE run_id = ?");
    hq.bind(1, run_id);
    if (hq.executeStep()) {
      RigHealthRecord h;
      std::uint64_t* counts[] = {&h.periods,         &h.complete_periods, &h.frames_sent,
                                 &h.frames_received, &h.missing_frames,   &h.late_frames,
                                 &h.send_failures,   &h.error_frames};
      for (int i = 0; i < 8; ++i) {
        *counts[i] = static_cast<std::uint64_t>(hq.getColumn(i).getInt64());
      }
      h.bus_state_end = hq.getColumn(8).getString();
      h.bus_state_worst = hq.getColumn(9).getString();
      h.tx_error_counter_max = static_cast<std::uint32_t>(hq.getColumn(10).getInt64());
      h.rx_error_counter_max = static_cast<std::uint32_t>(hq.getColumn(11).getInt64());
      h.bus_load = hq.getColumn(12).getDouble();
      h.bitrate_bit_s = hq.getColumn(13).getDouble();
      t.rig_health = std::move(h);
    }
    return t;
  });
}

void Store::add_trip(const TripRecord& trip) {
  write([&](Connection& c) {
    SQLite::Transaction tx(c.db);
    insert_trip(c.db, trip);
    tx.commit();
  });
}

std::vector<TripRecord> Store::trips(std::int64_t run_id) {
  return read([&](Connection& c) {
    SQLite::Statement q(c.db,
                        "SELECT reason, tick, value, time FROM trips WHERE run_id = ? ORDER BY id");
    q.bind(1, run_id);
    std::vector<TripRecord> out;
    while (q.executeStep()) {
      out.push_back({run_id, q.getColumn(0).getString(),
                     static_cast<std::uint64_t>(q.getColumn(1).getInt64()),
                     q.getColumn(2).getDouble(), q.getColumn(3).getString()});
    }
    return out;
  });
}

void Store::log_event(const std::string& kind, const std::string& message,
                      std::optional<std::int64_t> experiment_id) {
  write([&](Connection& c) { insert_event(c.db, kind, message, experiment_id); });
}

std::vector<Event> Store::events(std::int64_t limit) {
  return read([&](Connection& c) {
    SQLite::Statement q(c.db,
                        "SELECT id, time, kind, experiment_id, message FROM events "
                        "ORDER BY id DESC LIMIT ?");
    q.bind(1, limit);
    std::vector<Event> out;
    while (q.executeStep()) {
      out.push_back({q.getColumn(0).getInt64(), q.getColumn(1).getString(),
                     q.getColumn(2).getString(), optional_int(q.getColumn(3)),
                     q.getColumn(4).getString()});
    }
    return out;
  });
}

void Store::set_setting(const std::string& key, const std::string& value) {
  write([&](Connection& c) {
    SQLite::Statement q(c.db, "INSERT OR REPLACE INTO settings(key, value) VALUES (?, ?)");
    q.bind(1, key);
    q.bind(2, value);
    q.exec();
  });
}

std::optional<std::string> Store::setting(const std::string& key) {
  return read([&](Connection& c) -> std::optional<std::string> {
    SQLite::Statement q(c.db, "SELECT value FROM settings WHERE key = ?");
    q.bind(1, key);
    if (!q.executeStep()) return std::nullopt;
    return q.getColumn(0).getString();
  });
}

namespace {
constexpr const char* kTokenColumns = "name, role, created_at, revoked_at";
TokenRecord read_token(SQLite::Statement& q) {
  return {text(q.getColumn(0)), text(q.getColumn(1)), text(q.getColumn(2)), text(q.getColumn(3))};
}
}  // namespace

void Store::add_token(const std::string& name, const std::string& role, const std::string& hash) {
  if (hash.size() != 32) throw std::invalid_argument("hash: must be 32 bytes (SHA-256)");
  write([&](Connection& c) {
    SQLite::Database& db = c.db;
    SQLite::Transaction tx(db);
    SQLite::Statement q(db, std::string("INSERT INTO tokens(name, role, hash, created_at) "
                                        "VALUES (?1, ?2, ?3, ") +
                                kNow +
                                ") ON CONFLICT(name) DO UPDATE SET role = excluded.role, "
                                "hash = excluded.hash, created_at = excluded.created_at, "
                                "revoked_at = NULL WHERE tokens.revoked_at IS NOT NULL");
    q.bind(1, name);
    q.bind(2, role);
    q.bind(3, hash.data(), static_cast<int>(hash.size()));
    if (q.exec() == 0) throw Conflict("name: a token named '" + name + "' already exists");
    insert_event(db, "token", "created token " + name + " (" + role + ")", std::nullopt);
    tx.commit();
  });
}

std::vector<TokenRecord> Store::tokens() {
  return read([&](Connection& c) {
    SQLite::Statement q(c.db,
                        std::string("SELECT ") + kTokenColumns + " FROM tokens ORDER BY name");
    std::vector<TokenRecord> out;
    while (q.executeStep()) out.push_back(read_token(q));
    return out;
  });
}

std::optional<TokenRecord> Store::find_token_by_hash(const std::string& hash) {
  return read([&](Connection& c) -> std::optional<TokenRecord> {
    const Reuse q(c.cached(kFindToken));
    q->bind(1, hash.data(), static_cast<int>(hash.size()));
    if (!q->executeStep()) return std::nullopt;
    return read_token(*q);
  });
}

void Store::revoke_token(const std::string& name) {
  write([&](Connection& c) {
    SQLite::Transaction tx(c.db);
    SQLite::Statement q(c.db, std::string("UPDATE tokens SET revoked_at = ") + kNow +
                                  " WHERE name = ? AND revoked_at IS NULL");
    q.bind(1, name);
    if (q.exec() == 0) throw NotFound("name: no active token named '" + name + "'");
    insert_event(c.db, "token", "revoked token " + name, std::nullopt);
    tx.commit();
  });
}

std::int64_t Store::count_active_tokens() {
  return read([&](Connection& c) {
    const Reuse q(c.cached(kCountTokens));
    q->executeStep();
    return q->getColumn(0).getInt64();
  });
}

// --- joints, calibrations and acceptances --------------------------------------------------

namespace {

constexpr const char* kJointColumns =
    "serial, variant, profile, firmware_version, created_at, created_by";
constexpr const char* kCalibrationColumns =
    "serial, version, sensor_serial, calibrated_on, due_on, scale, offset_Nm, created_at, "
    "created_by";
constexpr const char* kAcceptanceSelect =
    "SELECT a.id, a.experiment_id, a.serial, a.calibration_version, a.recipe_name, "
    "a.recipe_version, a.recipe_hash, a.recipe_text, e.status, e.message, e.created_at, "
    "e.started_at, e.finished_at, a.verdict, a.n_pass, a.n_marginal, a.n_fail, a.n_error, "
    "a.records FROM acceptances AS a JOIN experiments AS e ON e.id = a.experiment_id ";

JointRecord read_joint(SQLite::Statement& q) {
  JointRecord r;
  r.serial = text(q.getColumn(0));
  r.fields.variant = text(q.getColumn(1));
  r.fields.profile = text(q.getColumn(2));
  r.fields.firmware_version = text(q.getColumn(3));
  r.created_at = text(q.getColumn(4));
  r.created_by = text(q.getColumn(5));
  return r;
}

CalibrationRecord read_calibration(SQLite::Statement& q) {
  CalibrationRecord r;
  r.serial = text(q.getColumn(0));
  r.version = q.getColumn(1).getInt64();
  r.fields.sensor_serial = text(q.getColumn(2));
  r.fields.calibrated_on = text(q.getColumn(3));
  r.fields.due_on = text(q.getColumn(4));
  r.fields.scale = q.getColumn(5).getDouble();
  r.fields.offset_Nm = q.getColumn(6).getDouble();
  r.created_at = text(q.getColumn(7));
  r.created_by = text(q.getColumn(8));
  return r;
}

AcceptanceRecord read_acceptance(SQLite::Statement& q) {
  AcceptanceRecord r;
  r.id = q.getColumn(0).getInt64();
  r.experiment_id = q.getColumn(1).getInt64();
  r.submitted.serial = text(q.getColumn(2));
  r.submitted.calibration_version = q.getColumn(3).getInt64();
  r.submitted.recipe_name = text(q.getColumn(4));
  r.submitted.recipe_version = text(q.getColumn(5));
  r.submitted.recipe_hash = text(q.getColumn(6));
  r.submitted.recipe_text = text(q.getColumn(7));
  r.status = parse_status(text(q.getColumn(8)));
  r.message = text(q.getColumn(9));
  r.submitted_at = text(q.getColumn(10));
  r.started_at = text(q.getColumn(11));
  r.finished_at = text(q.getColumn(12));
  r.verdict = text(q.getColumn(13));
  r.n_pass = q.getColumn(14).getInt64();
  r.n_marginal = q.getColumn(15).getInt64();
  r.n_fail = q.getColumn(16).getInt64();
  r.n_error = q.getColumn(17).getInt64();
  r.records = q.getColumn(18).getInt64();
  return r;
}

bool joint_exists(SQLite::Database& db, const std::string& serial) {
  SQLite::Statement q(db, "SELECT 1 FROM joints WHERE serial = ?");
  q.bind(1, serial);
  return q.executeStep();
}

std::string joint_name(const std::string& serial) {
  return "serial: no joint with serial '" + serial + "'";
}

}  // namespace

void Store::add_joint(const std::string& serial, const JointFields& f,
                      const std::string& created_by) {
  write([&](Connection& c) {
    SQLite::Transaction tx(c.db);
    if (joint_exists(c.db, serial)) {
      throw Conflict("serial: a joint with serial '" + serial + "' exists already");
    }
    SQLite::Statement q(c.db, std::string("INSERT INTO joints(") + kJointColumns +
                                  ") VALUES (?, ?, ?, ?, " + kNow + ", ?)");
    q.bind(1, serial);
    q.bind(2, f.variant);
    q.bind(3, f.profile);
    q.bind(4, f.firmware_version);
    q.bind(5, created_by);
    q.exec();
    insert_event(c.db, "joint", "joint " + serial + " created by " + created_by, std::nullopt);
    tx.commit();
  });
}

std::optional<JointRecord> Store::find_joint(const std::string& serial) {
  return read([&](Connection& c) -> std::optional<JointRecord> {
    SQLite::Statement q(c.db,
                        std::string("SELECT ") + kJointColumns + " FROM joints WHERE serial = ?");
    q.bind(1, serial);
    if (!q.executeStep()) return std::nullopt;
    return read_joint(q);
  });
}

JointRecord Store::joint(const std::string& serial) {
  auto j = find_joint(serial);
  if (!j) throw NotFound(joint_name(serial));
  return *j;
}

std::vector<JointRecord> Store::joints() {
  return read([&](Connection& c) {
    SQLite::Statement q(c.db,
                        std::string("SELECT ") + kJointColumns + " FROM joints ORDER BY serial");
    std::vector<JointRecord> out;
    while (q.executeStep()) out.push_back(read_joint(q));
    return out;
  });
}

void Store::update_joint(const std::string& serial, const JointFields& f, const std::string& by) {
  write([&](Connection& c) {
    SQLite::Transaction tx(c.db);
    SQLite::Statement q(c.db,
                        "UPDATE joints SET variant = ?, profile = ?, firmware_version = ? "
                        "WHERE serial = ?");
    q.bind(1, f.variant);
    q.bind(2, f.profile);
    q.bind(3, f.firmware_version);
    q.bind(4, serial);
    if (q.exec() == 0) throw NotFound(joint_name(serial));
    insert_event(c.db, "joint", "joint " + serial + " changed by " + by, std::nullopt);
    tx.commit();
  });
}

void Store::delete_joint(const std::string& serial, const std::string& by) {
  write([&](Connection& c) {
    SQLite::Transaction tx(c.db);
    if (!joint_exists(c.db, serial)) throw NotFound(joint_name(serial));
    SQLite::Statement n(c.db, "SELECT COUNT(*) FROM acceptances WHERE serial = ?");
    n.bind(1, serial);
    n.executeStep();
    if (const std::int64_t runs = n.getColumn(0).getInt64(); runs > 0) {
      throw Conflict("serial: joint '" + serial + "' has " + std::to_string(runs) +
                     " acceptance run(s): its evidence is kept, the joint cannot be deleted");
    }
    SQLite::Statement cal(c.db, "DELETE FROM calibrations WHERE serial = ?");
    cal.bind(1, serial);
    cal.exec();
    SQLite::Statement q(c.db, "DELETE FROM joints WHERE serial = ?");
    q.bind(1, serial);
    q.exec();
    insert_event(c.db, "joint", "joint " + serial + " deleted by " + by, std::nullopt);
    tx.commit();
  });
}

CalibrationRecord Store::add_calibration(const std::string& serial, const CalibrationFields& f,
                                         const std::string& created_by) {
  return write([&](Connection& c) {
    SQLite::Transaction tx(c.db);
    if (!joint_exists(c.db, serial)) throw NotFound(joint_name(serial));
    SQLite::Statement q(c.db, std::string("INSERT INTO calibrations(") + kCalibrationColumns +
                                  ") VALUES (?1, (SELECT COALESCE(MAX(version), 0) + 1 FROM "
                                  "calibrations WHERE serial = ?1), ?2, ?3, ?4, ?5, ?6, " +
                                  kNow + ", ?7)");
    q.bind(1, serial);
    q.bind(2, f.sensor_serial);
    q.bind(3, f.calibrated_on);
    q.bind(4, f.due_on);
    q.bind(5, f.scale);
    q.bind(6, f.offset_Nm);
    q.bind(7, created_by);
    q.exec();
    SQLite::Statement back(c.db, std::string("SELECT ") + kCalibrationColumns +
                                     " FROM calibrations WHERE serial = ? ORDER BY version DESC "
                                     "LIMIT 1");
    back.bind(1, serial);
    back.executeStep();
    CalibrationRecord r = read_calibration(back);
    insert_event(c.db, "joint",
                 "joint " + serial + ": calibration " + std::to_string(r.version) + " added by " +
                     created_by,
                 std::nullopt);
    tx.commit();
    return r;
  });
}

std::vector<CalibrationRecord> Store::calibrations(const std::string& serial) {
  return read([&](Connection& c) {
    SQLite::Statement q(c.db, std::string("SELECT ") + kCalibrationColumns +
                                  " FROM calibrations WHERE serial = ? ORDER BY version");
    q.bind(1, serial);
    std::vector<CalibrationRecord> out;
    while (q.executeStep()) out.push_back(read_calibration(q));
    return out;
  });
}

std::optional<CalibrationRecord> Store::latest_calibration(const std::string& serial) {
  return read([&](Connection& c) -> std::optional<CalibrationRecord> {
    SQLite::Statement q(c.db, std::string("SELECT ") + kCalibrationColumns +
                                  " FROM calibrations WHERE serial = ? ORDER BY version DESC "
                                  "LIMIT 1");
    q.bind(1, serial);
    if (!q.executeStep()) return std::nullopt;
    return read_calibration(q);
  });
}

std::int64_t Store::add_acceptance(const NewExperiment& e, const NewAcceptance& a) {
  return write([&](Connection& c) {
    SQLite::Database& db = c.db;
    SQLite::Transaction tx(db);
    if (!joint_exists(db, a.serial)) throw NotFound(joint_name(a.serial));
    SQLite::Statement q(db, std::string("INSERT INTO experiments(type, plan, status, "
                                        "submitted_by, created_at, queue_position) "
                                        "VALUES (?, ?, 'queued', ?, ") +
                                kNow +
                                ", (SELECT COALESCE(MAX(queue_position) + 1, 0) FROM "
                                "experiments WHERE status = 'queued'))");
    q.bind(1, e.type);
    q.bind(2, e.plan_json);
    q.bind(3, e.submitted_by);
    q.exec();
    const std::int64_t experiment = db.getLastInsertRowid();
    insert_event(db, "submitted", e.type + " of joint " + a.serial, experiment);
    SQLite::Statement ins(db,
                          "INSERT INTO acceptances(experiment_id, serial, calibration_version, "
                          "recipe_name, recipe_version, recipe_hash, recipe_text) "
                          "VALUES (?, ?, ?, ?, ?, ?, ?)");
    ins.bind(1, experiment);
    ins.bind(2, a.serial);
    ins.bind(3, a.calibration_version);
    ins.bind(4, a.recipe_name);
    ins.bind(5, a.recipe_version);
    ins.bind(6, a.recipe_hash);
    ins.bind(7, a.recipe_text);
    ins.exec();
    const std::int64_t id = db.getLastInsertRowid();
    tx.commit();
    return id;
  });
}

AcceptanceRecord Store::acceptance(std::int64_t id) {
  auto r = read([&](Connection& c) -> std::optional<AcceptanceRecord> {
    SQLite::Statement q(c.db, std::string(kAcceptanceSelect) + "WHERE a.id = ?");
    q.bind(1, id);
    if (!q.executeStep()) return std::nullopt;
    return read_acceptance(q);
  });
  if (!r) throw NotFound("acceptance " + std::to_string(id) + " does not exist");
  return *r;
}

std::optional<AcceptanceRecord> Store::acceptance_of_experiment(std::int64_t experiment) {
  return read([&](Connection& c) -> std::optional<AcceptanceRecord> {
    SQLite::Statement q(c.db, std::string(kAcceptanceSelect) + "WHERE a.experiment_id = ?");
    q.bind(1, experiment);
    if (!q.executeStep()) return std::nullopt;
    return read_acceptance(q);
  });
}

std::vector<AcceptanceRecord> Store::acceptances(const std::string& serial, std::int64_t limit) {
  return read([&](Connection& c) {
    SQLite::Statement q(c.db, std::string(kAcceptanceSelect) +
                                  "WHERE (?1 = '' OR a.serial = ?1) ORDER BY a.id DESC LIMIT ?2");
    q.bind(1, serial);
    q.bind(2, limit);
    std::vector<AcceptanceRecord> out;
    while (q.executeStep()) out.push_back(read_acceptance(q));
    return out;
  });
}

std::int64_t Store::add_acceptance_record(std::int64_t acceptance_id, const std::string& kind,
                                          const std::string& verdict,
                                          const std::string& record_json) {
  return write([&](Connection& c) {
    SQLite::Transaction tx(c.db);
    SQLite::Statement seq(c.db, "SELECT records FROM acceptances WHERE id = ?");
    seq.bind(1, acceptance_id);
    if (!seq.executeStep()) {
      throw NotFound("acceptance " + std::to_string(acceptance_id) + " does not exist");
    }
    const std::int64_t n = seq.getColumn(0).getInt64();
    seq.reset();
    SQLite::Statement ins(c.db,
                          "INSERT INTO acceptance_records(acceptance_id, seq, kind, record) "
                          "VALUES (?, ?, ?, ?)");
    ins.bind(1, acceptance_id);
    ins.bind(2, n);
    ins.bind(3, kind);
    ins.bind(4, record_json);
    ins.exec();
    const bool measurement = kind == "measurement";
    SQLite::Statement up(c.db,
                         "UPDATE acceptances SET records = records + 1, "
                         "n_pass = n_pass + ?2, n_marginal = n_marginal + ?3, "
                         "n_fail = n_fail + ?4, n_error = n_error + ?5, "
                         "verdict = CASE WHEN ?6 <> '' THEN ?6 ELSE verdict END WHERE id = ?1");
    up.bind(1, acceptance_id);
    up.bind(2, measurement && verdict == "pass" ? 1 : 0);
    up.bind(3, measurement && verdict == "marginal" ? 1 : 0);
    up.bind(4, measurement && verdict == "fail" ? 1 : 0);
    up.bind(5, kind == "test_error" ? 1 : 0);
    up.bind(6, kind == "verdict" ? verdict : std::string());
    up.exec();
    tx.commit();
    return n;
  });
}

std::vector<std::string> Store::acceptance_records(std::int64_t acceptance_id,
                                                   const std::string& kind) {
  return read([&](Connection& c) {
    SQLite::Statement q(c.db,
                        "SELECT record FROM acceptance_records WHERE acceptance_id = ?1 AND "
                        "(?2 = '' OR kind = ?2) ORDER BY seq");
    q.bind(1, acceptance_id);
    q.bind(2, kind);
    std::vector<std::string> out;
    while (q.executeStep()) out.push_back(q.getColumn(0).getString());
    return out;
  });
}

}  // namespace jointrig::db
