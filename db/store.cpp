#include "db/store.hpp"

#include <SQLiteCpp/Statement.h>
#include <SQLiteCpp/Transaction.h>
#include <sqlite3.h>

#include <algorithm>
#include <bit>
#include <cstring>
#include <stdexcept>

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

std::vector<double> decode_float64_le(const void* bytes, std::size_t size) {
  if (size % 8 != 0) throw std::runtime_error("samples.data: blob size is not a multiple of 8");
  const auto* p = static_cast<const unsigned char*>(bytes);
  std::vector<double> values(size / 8);
  for (std::size_t i = 0; i < values.size(); ++i) {
    std::uint64_t u = 0;
    for (std::size_t b = 0; b < 8; ++b) u |= static_cast<std::uint64_t>(p[i * 8 + b]) << (8 * b);
    values[i] = std::bit_cast<double>(u);
  }
  return values;
}

Store::Store(const std::string& path)
    : db_(path, SQLite::OPEN_READWRITE | SQLite::OPEN_CREATE | SQLite::OPEN_FULLMUTEX) {
  db_.exec("PRAGMA foreign_keys = ON");
  db_.setBusyTimeout(5000);
  if (path != ":memory:") {
    const std::string mode = db_.execAndGet("PRAGMA journal_mode = WAL").getString();
    if (mode != "wal") throw std::runtime_error(path + ": cannot enable WAL (mode " + mode + ")");
    db_.exec("PRAGMA synchronous = NORMAL");
  }
  migrate(db_);
}

int Store::schema_version() {
  const std::lock_guard lock(mutex_);
  return db::schema_version(db_);
}

std::string Store::journal_mode() {
  const std::lock_guard lock(mutex_);
  return db_.execAndGet("PRAGMA journal_mode").getString();
}

std::string Store::integrity_check() {
  const std::lock_guard lock(mutex_);
  return db_.execAndGet("PRAGMA integrity_check").getString();
}

std::int64_t Store::add_experiment(const NewExperiment& e) {
  const std::lock_guard lock(mutex_);
  SQLite::Transaction tx(db_);
  SQLite::Statement q(db_, std::string("INSERT INTO experiments(type, plan, status, submitted_by, "
                                       "created_at, queue_position, rerun_of) VALUES (?, ?, "
                                       "'queued', ?, ") +
                               kNow +
                               ", (SELECT COALESCE(MAX(queue_position) + 1, 0) FROM experiments "
                               "WHERE status = 'queued'), ?)");
  q.bind(1, e.type);
  q.bind(2, e.plan_json);
  q.bind(3, e.submitted_by);
  if (e.rerun_of) {
    q.bind(4, *e.rerun_of);
  } else {
    q.bind(4);
  }
  q.exec();
  const std::int64_t id = db_.getLastInsertRowid();
  insert_event(db_, "submitted",
               e.type + (e.rerun_of ? " (re-run of " + std::to_string(*e.rerun_of) + ")" : ""), id);
  tx.commit();
  return id;
}

std::optional<ExperimentRecord> Store::find_experiment(std::int64_t id) {
  const std::lock_guard lock(mutex_);
  SQLite::Statement q(
      db_, std::string("SELECT ") + kExperimentColumns + " FROM experiments WHERE id = ?");
  q.bind(1, id);
  if (!q.executeStep()) return std::nullopt;
  return read_experiment(q);
}

std::int64_t Store::revision() {
  const std::lock_guard lock(mutex_);
  return sqlite3_total_changes64(db_.getHandle());
}

ExperimentRecord Store::experiment(std::int64_t id) {
  auto r = find_experiment(id);
  if (!r) throw NotFound("experiment " + std::to_string(id) + " does not exist");
  return *r;
}

std::vector<ExperimentRecord> Store::experiments(std::int64_t limit) {
  const std::lock_guard lock(mutex_);
  SQLite::Statement q(db_, std::string("SELECT ") + kExperimentColumns +
                               " FROM experiments ORDER BY id DESC LIMIT ?");
  q.bind(1, limit);
  return read_experiments(q);
}

ExperimentPage Store::experiment_page(const ExperimentFilter& f) {
  const std::lock_guard lock(mutex_);
  const std::string where =
      " FROM experiments WHERE (?1 IS NULL OR status = ?1) AND "
      "(?2 IS NULL OR type = ?2)";
  const auto bind_filter = [&](SQLite::Statement& q) {
    if (f.status) q.bind(1, std::string(to_string(*f.status)));
    if (f.type) q.bind(2, *f.type);
  };
  // Under the mutex nothing writes between the count and the page.
  SQLite::Statement count(db_, "SELECT COUNT(*)" + where);
  bind_filter(count);
  ExperimentPage page;
  if (count.executeStep()) page.total = count.getColumn(0).getInt64();
  SQLite::Statement q(db_, std::string("SELECT ") + kExperimentColumns + where +
                               " ORDER BY id DESC LIMIT ?3 OFFSET ?4");
  bind_filter(q);
  q.bind(3, f.limit);
  q.bind(4, f.offset);
  page.items = read_experiments(q);
  return page;
}

std::vector<ExperimentRecord> Store::queue() {
  const std::lock_guard lock(mutex_);
  SQLite::Statement q(db_, std::string("SELECT ") + kExperimentColumns +
                               " FROM experiments WHERE status = 'queued' "
                               "ORDER BY queue_position, id");
  return read_experiments(q);
}

std::vector<ExperimentRecord> Store::with_status(ExperimentStatus status) {
  const std::lock_guard lock(mutex_);
  SQLite::Statement q(db_, std::string("SELECT ") + kExperimentColumns +
                               " FROM experiments WHERE status = ? ORDER BY id");
  q.bind(1, std::string(to_string(status)));
  return read_experiments(q);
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

}  // namespace

bool Store::transition(std::int64_t id, ExperimentStatus from, ExperimentStatus to,
                       const std::string& message) {
  const std::lock_guard lock(mutex_);
  SQLite::Transaction tx(db_);
  if (!apply_transition(db_, id, from, to, message)) return false;
  tx.commit();
  return true;
}

std::optional<std::int64_t> Store::start_experiment(std::int64_t id, const NewRun& run) {
  const std::lock_guard lock(mutex_);
  SQLite::Transaction tx(db_);
  if (!apply_transition(db_, id, ExperimentStatus::queued, ExperimentStatus::running, {})) {
    return std::nullopt;
  }
  SQLite::Statement q(db_, std::string("INSERT INTO runs(experiment_id, gains, profile, "
                                       "software_version, seed, started_at) VALUES (?, ?, ?, ?, "
                                       "?, ") +
                               kNow + ")");
  q.bind(1, id);
  q.bind(2, run.gains_json);
  q.bind(3, run.profile_snapshot);
  q.bind(4, run.software_version);
  q.bind(5, static_cast<std::int64_t>(run.seed));
  q.exec();
  const std::int64_t run_id = db_.getLastInsertRowid();
  tx.commit();
  return run_id;
}

void Store::reorder_queue(const std::vector<std::int64_t>& ids) {
  const std::lock_guard lock(mutex_);
  SQLite::Transaction tx(db_);
  std::vector<std::int64_t> queued;
  {
    SQLite::Statement q(db_, "SELECT id FROM experiments WHERE status = 'queued'");
    while (q.executeStep()) queued.push_back(q.getColumn(0).getInt64());
  }
  std::vector<std::int64_t> wanted = ids;
  std::sort(queued.begin(), queued.end());
  std::sort(wanted.begin(), wanted.end());
  if (queued != wanted) throw Conflict("queue order must list exactly the queued experiments");
  SQLite::Statement q(db_, "UPDATE experiments SET queue_position = ? WHERE id = ?");
  for (std::size_t i = 0; i < ids.size(); ++i) {
    q.bind(1, static_cast<std::int64_t>(i));
    q.bind(2, ids[i]);
    q.exec();
    q.reset();
  }
  insert_event(db_, "queue", "queue reordered", std::nullopt);
  tx.commit();
}

std::vector<std::int64_t> Store::interrupt_running(const std::string& message) {
  const std::lock_guard lock(mutex_);
  SQLite::Transaction tx(db_);
  std::vector<std::int64_t> ids;
  {
    SQLite::Statement q(db_, "SELECT id FROM experiments WHERE status = 'running' ORDER BY id");
    while (q.executeStep()) ids.push_back(q.getColumn(0).getInt64());
  }
  for (const auto id : ids) {
    apply_transition(db_, id, ExperimentStatus::running, ExperimentStatus::interrupted, message);
  }
  tx.commit();
  return ids;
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
  return r;
}
constexpr const char* kRunColumns =
    "id, experiment_id, gains, profile, software_version, seed, started_at, finished_at";
}  // namespace

std::vector<RunRecord> Store::runs(std::int64_t experiment_id) {
  const std::lock_guard lock(mutex_);
  SQLite::Statement q(
      db_, std::string("SELECT ") + kRunColumns + " FROM runs WHERE experiment_id = ? ORDER BY id");
  q.bind(1, experiment_id);
  std::vector<RunRecord> out;
  while (q.executeStep()) out.push_back(read_run(q));
  return out;
}

RunRecord Store::run(std::int64_t run_id) {
  const std::lock_guard lock(mutex_);
  SQLite::Statement q(db_, std::string("SELECT ") + kRunColumns + " FROM runs WHERE id = ?");
  q.bind(1, run_id);
  if (!q.executeStep()) throw NotFound("run " + std::to_string(run_id) + " does not exist");
  return read_run(q);
}

void Store::update_run(std::int64_t run_id, const NewRun& info) {
  const std::lock_guard lock(mutex_);
  SQLite::Statement q(db_,
                      "UPDATE runs SET gains = ?, profile = ?, software_version = ?, seed = ? "
                      "WHERE id = ?");
  q.bind(1, info.gains_json);
  q.bind(2, info.profile_snapshot);
  q.bind(3, info.software_version);
  q.bind(4, static_cast<std::int64_t>(info.seed));
  q.bind(5, run_id);
  if (q.exec() == 0) throw NotFound("run " + std::to_string(run_id) + " does not exist");
}

void Store::finish_run(std::int64_t run_id) {
  const std::lock_guard lock(mutex_);
  SQLite::Statement q(db_, std::string("UPDATE runs SET finished_at = ") + kNow +
                               " WHERE id = ? AND finished_at IS NULL");
  q.bind(1, run_id);
  q.exec();
}

void Store::write_chunks(const std::vector<SampleChunk>& chunks) {
  const std::lock_guard lock(mutex_);
  SQLite::Transaction tx(db_);
  SQLite::Statement q(db_,
                      "INSERT INTO samples(run_id, channel, chunk_index, first_sample, period_s, "
                      "count, data) VALUES (?, ?, ?, ?, ?, ?, ?)");
  for (const SampleChunk& c : chunks) {
    const std::string blob = encode_float64_le(c.data);
    q.bind(1, c.run_id);
    q.bind(2, c.channel);
    q.bind(3, c.chunk_index);
    q.bind(4, c.first_sample);
    q.bind(5, c.period_s);
    q.bind(6, static_cast<std::int64_t>(c.data.size()));
    q.bind(7, blob.data(), static_cast<int>(blob.size()));
    q.exec();
    q.reset();
  }
  tx.commit();
}

std::vector<SampleChunk> Store::chunks(std::int64_t run_id, const std::string& channel) {
  const std::lock_guard lock(mutex_);
  SQLite::Statement q(db_,
                      "SELECT chunk_index, first_sample, period_s, count, data FROM samples "
                      "WHERE run_id = ? AND channel = ? ORDER BY chunk_index");
  q.bind(1, run_id);
  q.bind(2, channel);
  std::vector<SampleChunk> out;
  while (q.executeStep()) {
    SampleChunk c;
    c.run_id = run_id;
    c.channel = channel;
    c.chunk_index = q.getColumn(0).getInt64();
    c.first_sample = q.getColumn(1).getInt64();
    c.period_s = q.getColumn(2).getDouble();
    const SQLite::Column data = q.getColumn(4);
    c.data = decode_float64_le(data.getBlob(), static_cast<std::size_t>(data.getBytes()));
    if (static_cast<std::int64_t>(c.data.size()) != q.getColumn(3).getInt64()) {
      throw std::runtime_error("samples: chunk " + std::to_string(c.chunk_index) + " of " +
                               channel + " holds a different number of samples than its count");
    }
    out.push_back(std::move(c));
  }
  return out;
}

std::vector<std::string> Store::channels(std::int64_t run_id) {
  const std::lock_guard lock(mutex_);
  SQLite::Statement q(db_,
                      "SELECT DISTINCT channel FROM samples WHERE run_id = ? ORDER BY channel");
  q.bind(1, run_id);
  std::vector<std::string> out;
  while (q.executeStep()) out.push_back(q.getColumn(0).getString());
  return out;
}

void Store::set_metrics(std::int64_t run_id, const std::string& metrics_json) {
  const std::lock_guard lock(mutex_);
  SQLite::Statement q(db_, "INSERT OR REPLACE INTO metrics(run_id, metrics) VALUES (?, ?)");
  q.bind(1, run_id);
  q.bind(2, metrics_json);
  q.exec();
}

std::optional<std::string> Store::metrics(std::int64_t run_id) {
  const std::lock_guard lock(mutex_);
  SQLite::Statement q(db_, "SELECT metrics FROM metrics WHERE run_id = ?");
  q.bind(1, run_id);
  if (!q.executeStep()) return std::nullopt;
  return q.getColumn(0).getString();
}

void Store::set_timing(std::int64_t run_id, const TimingRecord& t) {
  const std::lock_guard lock(mutex_);
  SQLite::Statement q(db_,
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
}

std::optional<TimingRecord> Store::timing(std::int64_t run_id) {
  const std::lock_guard lock(mutex_);
  SQLite::Statement q(db_,
                      "SELECT ticks, overruns, latency_p50_ns, latency_p99_ns, latency_p999_ns, "
                      "latency_max_ns, compute_p50_ns, compute_p99_ns, compute_p999_ns, "
                      "compute_max_ns, recorded_frames, dropped_frames FROM timing "
                      "WHERE run_id = ?");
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
  return t;
}

void Store::add_trip(const TripRecord& trip) {
  const std::lock_guard lock(mutex_);
  SQLite::Transaction tx(db_);
  SQLite::Statement q(db_, std::string("INSERT INTO trips(run_id, reason, tick, value, time) "
                                       "VALUES (?, ?, ?, ?, ") +
                               kNow + ")");
  q.bind(1, trip.run_id);
  q.bind(2, trip.reason);
  q.bind(3, static_cast<std::int64_t>(trip.tick));
  q.bind(4, trip.value);
  q.exec();
  std::optional<std::int64_t> experiment;
  {
    SQLite::Statement e(db_, "SELECT experiment_id FROM runs WHERE id = ?");
    e.bind(1, trip.run_id);
    if (e.executeStep()) experiment = e.getColumn(0).getInt64();
  }
  insert_event(db_, "trip",
               trip.reason + " at tick " + std::to_string(trip.tick) + " (value " +
                   std::to_string(trip.value) + ")",
               experiment);
  tx.commit();
}

std::vector<TripRecord> Store::trips(std::int64_t run_id) {
  const std::lock_guard lock(mutex_);
  SQLite::Statement q(db_,
                      "SELECT reason, tick, value, time FROM trips WHERE run_id = ? ORDER BY id");
  q.bind(1, run_id);
  std::vector<TripRecord> out;
  while (q.executeStep()) {
    out.push_back({run_id, q.getColumn(0).getString(),
                   static_cast<std::uint64_t>(q.getColumn(1).getInt64()),
                   q.getColumn(2).getDouble(), q.getColumn(3).getString()});
  }
  return out;
}

void Store::log_event(const std::string& kind, const std::string& message,
                      std::optional<std::int64_t> experiment_id) {
  const std::lock_guard lock(mutex_);
  insert_event(db_, kind, message, experiment_id);
}

std::vector<Event> Store::events(std::int64_t limit) {
  const std::lock_guard lock(mutex_);
  SQLite::Statement q(db_,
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
}

void Store::set_setting(const std::string& key, const std::string& value) {
  const std::lock_guard lock(mutex_);
  SQLite::Statement q(db_, "INSERT OR REPLACE INTO settings(key, value) VALUES (?, ?)");
  q.bind(1, key);
  q.bind(2, value);
  q.exec();
}

std::optional<std::string> Store::setting(const std::string& key) {
  const std::lock_guard lock(mutex_);
  SQLite::Statement q(db_, "SELECT value FROM settings WHERE key = ?");
  q.bind(1, key);
  if (!q.executeStep()) return std::nullopt;
  return q.getColumn(0).getString();
}

namespace {
constexpr const char* kTokenColumns = "name, role, created_at, revoked_at";
TokenRecord read_token(SQLite::Statement& q) {
  return {text(q.getColumn(0)), text(q.getColumn(1)), text(q.getColumn(2)), text(q.getColumn(3))};
}
}  // namespace

void Store::add_token(const std::string& name, const std::string& role, const std::string& hash) {
  if (hash.size() != 32) throw std::invalid_argument("hash: must be 32 bytes (SHA-256)");
  const std::lock_guard lock(mutex_);
  SQLite::Transaction tx(db_);
  SQLite::Statement q(db_, std::string("INSERT INTO tokens(name, role, hash, created_at) "
                                       "VALUES (?1, ?2, ?3, ") +
                               kNow +
                               ") ON CONFLICT(name) DO UPDATE SET role = excluded.role, "
                               "hash = excluded.hash, created_at = excluded.created_at, "
                               "revoked_at = NULL WHERE tokens.revoked_at IS NOT NULL");
  q.bind(1, name);
  q.bind(2, role);
  q.bind(3, hash.data(), static_cast<int>(hash.size()));
  if (q.exec() == 0) throw Conflict("name: a token named '" + name + "' already exists");
  insert_event(db_, "token", "created token " + name + " (" + role + ")", std::nullopt);
  tx.commit();
}

std::vector<TokenRecord> Store::tokens() {
  const std::lock_guard lock(mutex_);
  SQLite::Statement q(db_, std::string("SELECT ") + kTokenColumns + " FROM tokens ORDER BY name");
  std::vector<TokenRecord> out;
  while (q.executeStep()) out.push_back(read_token(q));
  return out;
}

std::optional<TokenRecord> Store::find_token_by_hash(const std::string& hash) {
  const std::lock_guard lock(mutex_);
  SQLite::Statement q(db_, std::string("SELECT ") + kTokenColumns +
                               " FROM tokens WHERE hash = ? AND revoked_at IS NULL");
  q.bind(1, hash.data(), static_cast<int>(hash.size()));
  if (!q.executeStep()) return std::nullopt;
  return read_token(q);
}

void Store::revoke_token(const std::string& name) {
  const std::lock_guard lock(mutex_);
  SQLite::Transaction tx(db_);
  SQLite::Statement q(db_, std::string("UPDATE tokens SET revoked_at = ") + kNow +
                               " WHERE name = ? AND revoked_at IS NULL");
  q.bind(1, name);
  if (q.exec() == 0) throw NotFound("name: no active token named '" + name + "'");
  insert_event(db_, "token", "revoked token " + name, std::nullopt);
  tx.commit();
}

std::int64_t Store::count_active_tokens() {
  const std::lock_guard lock(mutex_);
  return db_.execAndGet("SELECT COUNT(*) FROM tokens WHERE revoked_at IS NULL").getInt64();
}

}  // namespace jointrig::db
