#include "db/schema.hpp"

#include <SQLiteCpp/Statement.h>
#include <SQLiteCpp/Transaction.h>

#include <stdexcept>
#include <string>

namespace jointrig::db {

namespace {

constexpr std::string_view kVersion1 = R"sql(
CREATE TABLE experiments (
  id             INTEGER PRIMARY KEY AUTOINCREMENT,
  type           TEXT    NOT NULL,
  plan           TEXT    NOT NULL,
  status         TEXT    NOT NULL CHECK (status IN ('queued', 'running', 'completed', 'failed',
                                                    'tripped', 'cancelled', 'interrupted')),
  submitted_by   TEXT    NOT NULL DEFAULT '',
  created_at     TEXT    NOT NULL,
  started_at     TEXT,
  finished_at    TEXT,
  queue_position INTEGER,
  rerun_of       INTEGER REFERENCES experiments(id),
  message        TEXT    NOT NULL DEFAULT ''
);
CREATE INDEX experiments_status ON experiments(status, queue_position);

CREATE TABLE runs (
  id               INTEGER PRIMARY KEY AUTOINCREMENT,
  experiment_id    INTEGER NOT NULL REFERENCES experiments(id),
  gains            TEXT    NOT NULL DEFAULT '{}',
  profile          TEXT    NOT NULL DEFAULT '',
  software_version TEXT    NOT NULL DEFAULT '',
  seed             INTEGER NOT NULL DEFAULT 0,
  started_at       TEXT    NOT NULL,
  finished_at      TEXT
);
CREATE INDEX runs_experiment ON runs(experiment_id);

CREATE TABLE samples (
  run_id       INTEGER NOT NULL REFERENCES runs(id),
  channel      TEXT    NOT NULL,
  chunk_index  INTEGER NOT NULL,
  first_sample INTEGER NOT NULL,
  period_s     REAL    NOT NULL,
  count        INTEGER NOT NULL,
  data         BLOB    NOT NULL,  -- little-endian float64 x count
  PRIMARY KEY (run_id, channel, chunk_index)
) WITHOUT ROWID;

CREATE TABLE metrics (
  run_id  INTEGER PRIMARY KEY REFERENCES runs(id),
  metrics TEXT NOT NULL
);

CREATE TABLE timing (
  run_id          INTEGER PRIMARY KEY REFERENCES runs(id),
  ticks           INTEGER NOT NULL,
  overruns        INTEGER NOT NULL,
  latency_p50_ns  INTEGER NOT NULL,
  latency_p99_ns  INTEGER NOT NULL,
  latency_p999_ns INTEGER NOT NULL,
  latency_max_ns  INTEGER NOT NULL,
  compute_p50_ns  INTEGER NOT NULL,
  compute_p99_ns  INTEGER NOT NULL,
  compute_p999_ns INTEGER NOT NULL,
  compute_max_ns  INTEGER NOT NULL
);

CREATE TABLE trips (
  id     INTEGER PRIMARY KEY AUTOINCREMENT,
  run_id INTEGER NOT NULL REFERENCES runs(id),
  reason TEXT    NOT NULL,
  tick   INTEGER NOT NULL,
  value  REAL    NOT NULL,
  time   TEXT    NOT NULL
);

CREATE TABLE events (
  id            INTEGER PRIMARY KEY AUTOINCREMENT,
  time          TEXT    NOT NULL,
  kind          TEXT    NOT NULL,
  experiment_id INTEGER REFERENCES experiments(id),
  message       TEXT    NOT NULL
);

CREATE TABLE settings (
  key   TEXT PRIMARY KEY,
  value TEXT NOT NULL
);
)sql";

// Access tokens of the HTTP API. Only the SHA-256 of a token's secret is stored; a revoked token
// keeps its row (revoked_at set) until its name is reused.
constexpr std::string_view kVersion2 = R"sql(
CREATE TABLE tokens (
  name       TEXT PRIMARY KEY,
  role       TEXT NOT NULL CHECK (role IN ('viewer', 'operator', 'admin')),
  hash       BLOB NOT NULL CHECK (length(hash) = 32),  -- SHA-256 of the secret
  created_at TEXT NOT NULL,
  revoked_at TEXT
);
CREATE UNIQUE INDEX tokens_hash ON tokens(hash);
)sql";

// What the recorder stored of a run and what the tick had to drop (a full queue).
constexpr std::string_view kVersion3 = R"sql(
ALTER TABLE timing ADD COLUMN recorded_frames INTEGER NOT NULL DEFAULT 0;
ALTER TABLE timing ADD COLUMN dropped_frames  INTEGER NOT NULL DEFAULT 0;
)sql";

// The run's own sample period (a later profile may have another), filled in for the runs
// before it from their stored chunks.
constexpr std::string_view kVersion4 = R"sql(
ALTER TABLE runs ADD COLUMN period_s REAL;
UPDATE runs SET period_s = (SELECT s.period_s FROM samples AS s WHERE s.run_id = runs.id
                            ORDER BY s.channel, s.chunk_index LIMIT 1);
)sql";

// Joint records and their acceptances (issue 14). A joint is known by its serial number. Each
// calibration of its torque sensor is a version 1..n that is never changed (a new calibration is
// a new version). Every acceptance is an experiment of type "acceptance" (the queue runs it) that
// names its joint, the calibration version it used and the recipe (with its text, so that the
// battery runs exactly what was submitted); each report record is a row, stored as the battery
// produces it, and the counters and verdict follow the records in the same transaction. A joint
// with acceptances cannot be deleted (RESTRICT): evidence is not deleted.
constexpr std::string_view kVersion5 = R"sql(
CREATE TABLE joints (
  serial           TEXT PRIMARY KEY,
  variant          TEXT NOT NULL,
  profile          TEXT NOT NULL,
  firmware_version TEXT NOT NULL DEFAULT '',
  created_at       TEXT NOT NULL,
  created_by       TEXT NOT NULL DEFAULT ''
);

CREATE TABLE calibrations (
  serial        TEXT    NOT NULL REFERENCES joints(serial) ON DELETE CASCADE,
  version       INTEGER NOT NULL CHECK (version >= 1),
  sensor_serial TEXT    NOT NULL,
  calibrated_on TEXT    NOT NULL,  -- YYYY-MM-DD
  due_on        TEXT    NOT NULL,  -- YYYY-MM-DD
  scale         REAL    NOT NULL,
  offset_Nm     REAL    NOT NULL,
  created_at    TEXT    NOT NULL,
  created_by    TEXT    NOT NULL DEFAULT '',
  PRIMARY KEY (serial, version)
) WITHOUT ROWID;

CREATE TABLE acceptances (
  id                  INTEGER PRIMARY KEY AUTOINCREMENT,
  experiment_id       INTEGER NOT NULL UNIQUE REFERENCES experiments(id),
  serial              TEXT    NOT NULL REFERENCES joints(serial) ON DELETE RESTRICT,
  calibration_version INTEGER NOT NULL,
  recipe_name         TEXT    NOT NULL,
  recipe_version      TEXT    NOT NULL,
  recipe_hash         TEXT    NOT NULL,
  recipe_text         TEXT    NOT NULL,
  verdict             TEXT CHECK (verdict IN ('pass', 'marginal', 'fail', 'error')),
  n_pass              INTEGER NOT NULL DEFAULT 0,
  n_marginal          INTEGER NOT NULL DEFAULT 0,
  n_fail              INTEGER NOT NULL DEFAULT 0,
  n_error             INTEGER NOT NULL DEFAULT 0,
  records             INTEGER NOT NULL DEFAULT 0
);
CREATE INDEX acceptances_serial ON acceptances(serial, id);

CREATE TABLE acceptance_records (
  acceptance_id INTEGER NOT NULL REFERENCES acceptances(id),
  seq           INTEGER NOT NULL,
  kind          TEXT    NOT NULL,
  record        TEXT    NOT NULL,  -- one JSON object of daemon/acceptance/report_schema.json
  PRIMARY KEY (acceptance_id, seq)
) WITHOUT ROWID;
)sql";

// The bus's health over a run (issue 13), beside its timing: counts over the run, the bus state
// at its end and the worst during it, the error counters' maxima, the bus load (0..1) and bit rate.
// A run on a rig without a bus (the simulated rig) has no row.
constexpr std::string_view kVersion6 = R"sql(
CREATE TABLE rig_health (
  run_id               INTEGER PRIMARY KEY REFERENCES runs(id),
  periods              INTEGER NOT NULL,
  complete_periods     INTEGER NOT NULL,
  frames_sent          INTEGER NOT NULL,
  frames_received      INTEGER NOT NULL,
  missing_frames       INTEGER NOT NULL,
  late_frames          INTEGER NOT NULL,
  send_failures        INTEGER NOT NULL,
  error_frames         INTEGER NOT NULL,
  bus_state_end        TEXT    NOT NULL,
  bus_state_worst      TEXT    NOT NULL,
  tx_error_counter_max INTEGER NOT NULL,
  rx_error_counter_max INTEGER NOT NULL,
  bus_load             REAL    NOT NULL,
  bitrate_bit_s        REAL    NOT NULL
);
)sql";

constexpr Migration kMigrations[] = {{1, kVersion1}, {2, kVersion2}, {3, kVersion3},
                                     {4, kVersion4}, {5, kVersion5}, {6, kVersion6}};

void ensure_version_table(SQLite::Database& db) {
  db.exec(
      "CREATE TABLE IF NOT EXISTS schema_version ("
      " version INTEGER PRIMARY KEY, applied_at TEXT NOT NULL)");
}

}  // namespace

std::span<const Migration> migrations() {
  return kMigrations;
}

int schema_version(SQLite::Database& db) {
  if (!db.tableExists("schema_version")) return 0;
  return db.execAndGet("SELECT COALESCE(MAX(version), 0) FROM schema_version").getInt();
}

int migrate(SQLite::Database& db, std::span<const Migration> steps) {
  for (std::size_t i = 0; i < steps.size(); ++i) {
    if (steps[i].version != static_cast<int>(i) + 1) {
      throw std::runtime_error("schema migrations must be numbered 1, 2, 3, ... (step " +
                               std::to_string(i) + " is version " +
                               std::to_string(steps[i].version) + ")");
    }
  }
  ensure_version_table(db);
  const int current = schema_version(db);
  const int latest = static_cast<int>(steps.size());
  if (current > latest) {
    throw std::runtime_error("database schema version " + std::to_string(current) +
                             " is newer than this build knows (" + std::to_string(latest) + ")");
  }
  for (const Migration& m : steps) {
    if (m.version <= current) continue;
    SQLite::Transaction tx(db);
    db.exec(std::string(m.sql));
    SQLite::Statement mark(db,
                           "INSERT INTO schema_version(version, applied_at) "
                           "VALUES (?, strftime('%Y-%m-%dT%H:%M:%fZ', 'now'))");
    mark.bind(1, m.version);
    mark.exec();
    tx.commit();
  }
  return schema_version(db);
}

}  // namespace jointrig::db
