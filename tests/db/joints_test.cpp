// Joint records, calibration versions and acceptances in the store (issue 14).

#include <SQLiteCpp/Database.h>
#include <gtest/gtest.h>

#include <filesystem>

#include "db/schema.hpp"
#include "db/store.hpp"
#include "tests/support/temp_dir.hpp"

namespace jointrig::db {
namespace {

using S = ExperimentStatus;

JointFields fields(const std::string& variant = "default") {
  return {variant, "default", "fw-1.0"};
}

CalibrationFields cal(const std::string& due = "2099-01-01") {
  return {"TS-1", "2026-01-01", due, 1.01, -0.02};
}

NewAcceptance acceptance_of(const std::string& serial, std::int64_t version) {
  return {serial, version, "default", "1", std::string(64, 'a'), "name = \"default\"\n"};
}

TEST(Joints, AddFindUpdateAndRefuseADuplicateSerial) {
  Store store(":memory:");
  store.add_joint("J-1", fields(), "alice");
  EXPECT_THROW(store.add_joint("J-1", fields("other"), "bob"), Conflict);
  const JointRecord j = store.joint("J-1");
  EXPECT_EQ(j.fields.variant, "default");  // the duplicate changed nothing
  EXPECT_EQ(j.fields.firmware_version, "fw-1.0");
  EXPECT_EQ(j.created_by, "alice");
  EXPECT_EQ(j.created_at.size(), std::string("2026-01-31T12:00:00.000Z").size());
  EXPECT_FALSE(store.find_joint("J-2"));
  EXPECT_THROW((void)store.joint("J-2"), NotFound);
  store.update_joint("J-1", {"v2", "default", "fw-2.0"}, "bob");
  EXPECT_EQ(store.joint("J-1").fields.variant, "v2");
  EXPECT_EQ(store.joint("J-1").fields.firmware_version, "fw-2.0");
  EXPECT_THROW(store.update_joint("J-2", fields(), "bob"), NotFound);
  store.add_joint("A-0", fields(), "alice");
  const auto all = store.joints();
  ASSERT_EQ(all.size(), 2u);
  EXPECT_EQ(all[0].serial, "A-0");  // by serial
}

// A new calibration is a new version; versions count per joint and are never rewritten.
TEST(Joints, CalibrationsAreVersionedPerJoint) {
  Store store(":memory:");
  store.add_joint("J-1", fields(), "alice");
  store.add_joint("J-2", fields(), "alice");
  EXPECT_FALSE(store.latest_calibration("J-1"));
  EXPECT_EQ(store.add_calibration("J-1", cal(), "alice").version, 1);
  EXPECT_EQ(store.add_calibration("J-2", cal(), "alice").version, 1);
  CalibrationFields second = cal("2099-06-01");
  second.scale = 0.99;
  const CalibrationRecord r = store.add_calibration("J-1", second, "bob");
  EXPECT_EQ(r.version, 2);
  EXPECT_EQ(r.fields.due_on, "2099-06-01");
  EXPECT_EQ(r.created_by, "bob");
  const auto all = store.calibrations("J-1");
  ASSERT_EQ(all.size(), 2u);
  EXPECT_EQ(all[0].version, 1);
  EXPECT_EQ(all[0].fields.scale, 1.01);  // version 1 unchanged
  EXPECT_EQ(all[0].fields.offset_Nm, -0.02);
  EXPECT_EQ(store.latest_calibration("J-1")->version, 2);
  EXPECT_THROW(store.add_calibration("J-9", cal(), "bob"), NotFound);
}

TEST(Joints, DeletingAJointWithAcceptancesIsRefusedAndKeepsEverything) {
  Store store(":memory:");
  store.add_joint("J-1", fields(), "alice");
  store.add_calibration("J-1", cal(), "alice");
  store.add_joint("J-2", fields(), "alice");
  store.add_calibration("J-2", cal(), "alice");
  const std::int64_t a =
      store.add_acceptance({"acceptance", "{}", "op", {}}, acceptance_of("J-1", 1));
  EXPECT_THROW(store.delete_joint("J-1", "admin"), Conflict);
  EXPECT_TRUE(store.find_joint("J-1"));
  EXPECT_EQ(store.calibrations("J-1").size(), 1u);
  EXPECT_EQ(store.acceptance(a).submitted.serial, "J-1");
  // Without acceptances: the joint and its calibrations go.
  store.delete_joint("J-2", "admin");
  EXPECT_FALSE(store.find_joint("J-2"));
  EXPECT_TRUE(store.calibrations("J-2").empty());
  EXPECT_THROW(store.delete_joint("J-2", "admin"), NotFound);
}

// The acceptance and its experiment are one insert; the experiment is queued like any other.
TEST(Joints, AnAcceptanceIsAQueuedExperimentWithItsRecords) {
  Store store(":memory:");
  EXPECT_THROW(store.add_acceptance({"acceptance", "{}", "op", {}}, acceptance_of("J-1", 1)),
               NotFound);
  EXPECT_EQ(store.count_queued(), 0);  // nothing half-written
  store.add_joint("J-1", fields(), "alice");
  const std::int64_t a =
      store.add_acceptance({"acceptance", "{}", "op", {}}, acceptance_of("J-1", 1));
  const AcceptanceRecord r = store.acceptance(a);
  EXPECT_EQ(store.queue_ids(), std::vector<std::int64_t>{r.experiment_id});
  EXPECT_EQ(store.experiment(r.experiment_id).type, "acceptance");
  EXPECT_EQ(r.status, S::queued);
  EXPECT_EQ(r.submitted.recipe_text, "name = \"default\"\n");
  EXPECT_TRUE(r.verdict.empty());
  EXPECT_EQ(store.acceptance_of_experiment(r.experiment_id)->id, a);
  EXPECT_FALSE(store.acceptance_of_experiment(r.experiment_id + 100));
  EXPECT_THROW((void)store.acceptance(a + 100), NotFound);

  EXPECT_EQ(store.add_acceptance_record(a, "header", "", R"({"record":"header"})"), 0);
  store.add_acceptance_record(a, "measurement", "pass", R"({"record":"measurement","n":1})");
  store.add_acceptance_record(a, "measurement", "fail", R"({"record":"measurement","n":2})");
  store.add_acceptance_record(a, "measurement", "marginal", R"({"record":"measurement","n":3})");
  store.add_acceptance_record(a, "test_error", "", R"({"record":"test_error"})");
  AcceptanceRecord mid = store.acceptance(a);
  EXPECT_EQ(mid.records, 5);
  EXPECT_EQ(mid.n_pass, 1);
  EXPECT_EQ(mid.n_fail, 1);
  EXPECT_EQ(mid.n_marginal, 1);
  EXPECT_EQ(mid.n_error, 1);
  EXPECT_TRUE(mid.verdict.empty());
  EXPECT_EQ(store.add_acceptance_record(a, "verdict", "error", R"({"record":"verdict"})"), 5);
  EXPECT_EQ(store.acceptance(a).verdict, "error");
  const auto all = store.acceptance_records(a);
  ASSERT_EQ(all.size(), 6u);
  EXPECT_EQ(all[2], R"({"record":"measurement","n":2})");
  EXPECT_EQ(store.acceptance_records(a, "measurement").size(), 3u);
  EXPECT_THROW(store.add_acceptance_record(a + 100, "header", "", "{}"), NotFound);
}

// A process that dies during a battery: the stored records stay, the acceptance's experiment
// becomes interrupted at the next start, and the file is sound.
TEST(Joints, RecordsSurviveAnInterruptedBattery) {
  const test::TempDir dir;
  const std::string path = dir.file("lab.db");
  std::int64_t a = 0;
  {
    Store store(path);
    store.add_joint("J-1", fields(), "alice");
    a = store.add_acceptance({"acceptance", "{}", "op", {}}, acceptance_of("J-1", 1));
    const auto e = store.acceptance(a).experiment_id;
    ASSERT_TRUE(store.start_experiment(e, {}));
    store.add_acceptance_record(a, "header", "", R"({"record":"header"})");
    store.add_acceptance_record(a, "measurement", "pass", R"({"record":"measurement"})");
  }
  Store again(path);
  EXPECT_EQ(again.interrupt_running("restart").size(), 1u);
  const AcceptanceRecord r = again.acceptance(a);
  EXPECT_EQ(r.status, S::interrupted);
  EXPECT_EQ(r.records, 2);
  EXPECT_EQ(again.acceptance_records(a).size(), 2u);
  EXPECT_EQ(again.integrity_check(), "ok");
}

// Schema 4 -> 5 adds the tables and keeps what was there.
TEST(Joints, AVersionFourDatabaseGainsTheJointTables) {
  SQLite::Database db(":memory:", SQLite::OPEN_READWRITE | SQLite::OPEN_CREATE);
  ASSERT_EQ(migrate(db, migrations().first(4)), 4);
  db.exec(
      "INSERT INTO experiments(type, plan, status, created_at) "
      "VALUES ('step', '{}', 'completed', 'then')");
  EXPECT_FALSE(db.tableExists("joints"));
  EXPECT_EQ(migrate(db, migrations().first(5)), 5);
  for (const char* t : {"joints", "calibrations", "acceptances", "acceptance_records"}) {
    EXPECT_TRUE(db.tableExists(t)) << t;
  }
  EXPECT_EQ(db.execAndGet("SELECT COUNT(*) FROM experiments").getInt(), 1);
}

}  // namespace
}  // namespace jointrig::db
