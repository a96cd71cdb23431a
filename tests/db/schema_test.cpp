#include "db/schema.hpp"

#include <SQLiteCpp/Database.h>
#include <gtest/gtest.h>

#include "db/store.hpp"
#include "tests/support/temp_dir.hpp"

namespace jointrig::db {
namespace {

SQLite::Database memory() {
  return SQLite::Database(":memory:", SQLite::OPEN_READWRITE | SQLite::OPEN_CREATE);
}

TEST(Schema, MigratesAnEmptyDatabaseToTheLatestVersion) {
  auto db = memory();
  EXPECT_EQ(schema_version(db), 0);
  const int v = migrate(db);
  EXPECT_EQ(v, static_cast<int>(migrations().size()));
  EXPECT_GE(v, 1);
  for (const char* table : {"experiments", "runs", "samples", "metrics", "timing", "trips",
                            "events", "settings", "tokens", "schema_version"}) {
    EXPECT_TRUE(db.tableExists(table)) << table;
  }
  EXPECT_EQ(db.execAndGet("SELECT COUNT(*) FROM schema_version").getInt(), v);
}

TEST(Schema, ReopeningAnExistingDatabaseKeepsItsDataAndVersion) {
  test::TempDir dir;
  const std::string path = dir.file("jointrig.db");
  std::int64_t id = 0;
  {
    Store store(path);
    id = store.add_experiment({"step", R"({"amplitude_Nm": 2})", "alice", {}});
  }
  Store again(path);
  EXPECT_EQ(again.schema_version(), static_cast<int>(migrations().size()));
  EXPECT_EQ(again.experiment(id).plan_json, R"({"amplitude_Nm": 2})");
  EXPECT_EQ(again.journal_mode(), "wal");
}

constexpr Migration kSteps[] = {
    {1, "CREATE TABLE a (x INTEGER)"},
    {2, "CREATE TABLE b (y INTEGER); INSERT INTO a VALUES (2)"},
    {3, "CREATE TABLE c (z INTEGER); INSERT INTO a VALUES (3)"},
};

// A database at version 1 gets steps 2 and 3, in order, and step 1 is not re-run (it would fail:
// table a exists).
TEST(Schema, AppliesOnlyTheMissingStepsInOrder) {
  auto db = memory();
  EXPECT_EQ(migrate(db, std::span(kSteps, 1)), 1);
  db.exec("INSERT INTO a VALUES (1)");
  EXPECT_EQ(migrate(db, kSteps), 3);
  SQLite::Statement q(db, "SELECT x FROM a ORDER BY rowid");
  std::vector<int> order;
  while (q.executeStep()) order.push_back(q.getColumn(0).getInt());
  EXPECT_EQ(order, (std::vector<int>{1, 2, 3}));
  EXPECT_TRUE(db.tableExists("c"));
  EXPECT_EQ(migrate(db, kSteps), 3);  // idempotent
}

// A version-1 database (written before access tokens existed) gains the tokens table and keeps
// its experiments.
TEST(Schema, UpgradesAVersionOneDatabaseToTokens) {
  auto db = memory();
  ASSERT_EQ(migrate(db, migrations().first(1)), 1);
  db.exec(
      "INSERT INTO experiments(type, plan, status, created_at) "
      "VALUES ('step', '{}', 'queued', 'then')");
  EXPECT_FALSE(db.tableExists("tokens"));
  EXPECT_EQ(migrate(db), static_cast<int>(migrations().size()));
  EXPECT_TRUE(db.tableExists("tokens"));
  EXPECT_EQ(db.execAndGet("SELECT COUNT(*) FROM experiments").getInt(), 1);
}

// A version-2 database keeps its timing rows; the recorder's figures of those runs read as 0.
TEST(Schema, UpgradesAVersionTwoDatabaseToRecorderFigures) {
  auto db = memory();
  ASSERT_EQ(migrate(db, migrations().first(2)), 2);
  db.exec(
      "INSERT INTO experiments(type, plan, status, created_at) "
      "VALUES ('step', '{}', 'completed', 'then');"
      "INSERT INTO runs(experiment_id, started_at) VALUES (1, 'then');"
      "INSERT INTO timing VALUES (1, 8000, 0, 1, 2, 3, 4, 5, 6, 7, 8)");
  EXPECT_EQ(migrate(db, migrations().first(3)), 3);
  EXPECT_EQ(db.execAndGet("SELECT ticks FROM timing").getInt(), 8000);
  EXPECT_EQ(db.execAndGet("SELECT recorded_frames + dropped_frames FROM timing").getInt(), 0);
}

// A version-3 database's runs get their own period from their stored chunks (none for a run
// without samples).
TEST(Schema, UpgradesAVersionThreeDatabaseToRunPeriodsFromTheirChunks) {
  auto db = memory();
  ASSERT_EQ(migrate(db, migrations().first(3)), 3);
  db.exec(
      "INSERT INTO experiments(type, plan, status, created_at) "
      "VALUES ('step', '{}', 'completed', 'then');"
      "INSERT INTO runs(experiment_id, started_at) VALUES (1, 'then');"
      "INSERT INTO runs(experiment_id, started_at) VALUES (1, 'then');"
      "INSERT INTO samples VALUES (1, 'iq_A', 0, 0, 0.00025, 1, zeroblob(8))");
  EXPECT_EQ(migrate(db, migrations().first(4)), 4);
  EXPECT_EQ(db.execAndGet("SELECT period_s FROM runs WHERE id = 1").getDouble(), 0.00025);
  EXPECT_TRUE(db.execAndGet("SELECT period_s FROM runs WHERE id = 2").isNull());
}

// A version-5 database (before the bus's health) keeps its runs' timing, which has no bus health;
// the store then writes and reads a run's bus health.
TEST(Schema, UpgradesAVersionFiveDatabaseToRigHealth) {
  test::TempDir dir;
  const std::string path = dir.file("v5.db");
  {
    SQLite::Database db(path, SQLite::OPEN_READWRITE | SQLite::OPEN_CREATE);
    ASSERT_EQ(migrate(db, migrations().first(5)), 5);
    EXPECT_FALSE(db.tableExists("rig_health"));
    db.exec(
        "INSERT INTO experiments(type, plan, status, created_at) "
        "VALUES ('step', '{}', 'completed', 'then');"
        "INSERT INTO runs(experiment_id, started_at) VALUES (1, 'then');"
        "INSERT INTO timing VALUES (1, 8000, 0, 1, 2, 3, 4, 5, 6, 7, 8, 8000, 0)");
  }
  Store store(path);
  EXPECT_EQ(store.schema_version(), 6);
  auto t = store.timing(1);
  ASSERT_TRUE(t.has_value());
  EXPECT_EQ(t->ticks, 8000u);
  EXPECT_EQ(t->recorded_frames, 8000u);
  EXPECT_FALSE(t->rig_health.has_value());
  RigHealthRecord h;
  h.frames_sent = 5;
  h.missing_frames = 1;
  h.bus_state_end = "bus_off";
  h.bus_load = 0.25;
  h.bitrate_bit_s = 500e3;
  t->rig_health = h;
  store.set_timing(1, *t);
  EXPECT_EQ(store.timing(1), t);
}

TEST(Schema, AFailingStepLeavesTheLastCompletedVersion) {
  constexpr Migration bad[] = {
      {1, "CREATE TABLE a (x INTEGER)"},
      {2, "CREATE TABLE b (y INTEGER); INSERT INTO nowhere VALUES (1)"},
  };
  auto db = memory();
  EXPECT_THROW(migrate(db, bad), SQLite::Exception);
  EXPECT_EQ(schema_version(db), 1);
  EXPECT_FALSE(db.tableExists("b"));  // step 2 rolled back whole
}

TEST(Schema, RefusesANewerDatabaseAndGappedSteps) {
  auto db = memory();
  migrate(db, kSteps);
  try {
    migrate(db, std::span(kSteps, 2));
    FAIL();
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("version 3 is newer"), std::string::npos) << e.what();
  }
  constexpr Migration gapped[] = {{1, "SELECT 1"}, {3, "SELECT 1"}};
  auto fresh = memory();
  EXPECT_THROW(migrate(fresh, gapped), std::runtime_error);
  EXPECT_EQ(schema_version(fresh), 0);
}

}  // namespace
}  // namespace jointrig::db
