#include "daemon/acceptance/report.hpp"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <limits>
#include <string>
#include <utility>

#include "daemon/acceptance/battery.hpp"
#include "rigs/profile/profile.hpp"
#include "rt_core/core/field_error.hpp"
#include "tests/daemon/acceptance/fake_tests.hpp"

namespace jointrig::acceptance {
namespace {

namespace json = boost::json;
using testing::FakeRegistry;
using testing::FakeTest;
using testing::returns;

class ReportTest : public ::testing::Test {
 protected:
  ReportTest()
      : dir(std::filesystem::temp_directory_path() /
            ("jointrig_report_test_" + std::to_string(::getpid()))),
        profile(load_profile("default")),
        executor(profile) {
    std::filesystem::create_directories(dir);
    reg.add(FakeTest("zero", {{"offset_Nm", "N m", ""}}, returns({{"offset_Nm", 0.01}}), true));
    reg.add(FakeTest("twist", {{"k1_Nm_rad", "N m/rad", ""}}, [](TestContext&) {
      TestOutput out;
      out.measurements.push_back({"k1_Nm_rad", "N m/rad", std::nullopt, "no fit"});
      out.plots.push_back(
          {"torque_twist",
           "Torque-twist",
           "torsion torque [N m]",
           "twist [rad]",
           {{"loop", {0.0, 1.0, 2.0}, {0.0, std::numeric_limits<double>::quiet_NaN(), 2e-4}}}});
      out.identified["Ks_Nm_rad"] = 1.2e4;
      return out;
    }));
    recipe = parse_recipe(R"(version = "2"
variant = "default"
controller = "ttc_mnc"
[tests.zero.offset_Nm]
unit = "N m"
low = -0.05
high = 0.05
[tests.twist.k1_Nm_rad]
unit = "N m/rad"
low = 1e4
)",
                          "r.toml", "r", reg.lookup());
  }
  ~ReportTest() override { std::filesystem::remove_all(dir); }

  std::vector<json::object> run_to_file(std::stop_token stop = {}) {
    ReportWriter w(dir / "report.ndjson");
    const BatteryInput in{recipe, profile,        executor, reg.lookup(), {{"serial", "J-7"}},
                          "v1",   std::move(stop)};
    (void)run_battery(in, [&w](const json::object& r) { w.write(r); });
    return read_report(dir / "report.ndjson");
  }

  std::filesystem::path dir;
  RigProfile profile;
  OfflineExecutor executor;
  FakeRegistry reg;
  Recipe recipe;
};

// The field validate_report() names, or "" if it accepts.
std::string rejected(const std::vector<json::object>& records, bool complete) {
  try {
    validate_report(records, complete);
  } catch (const FieldError& e) {
    return e.field();
  }
  return "";
}

TEST_F(ReportTest, AFullReportValidatesAgainstTheSchema) {
  const auto records = run_to_file();
  ASSERT_EQ(records.size(), 6U);  // header, 2 x (measurement, test), verdict
  EXPECT_EQ(rejected(records, true), "");
  EXPECT_EQ(records.back().at("verdict").as_string(), "fail");  // k1 was not measured
  EXPECT_TRUE(records[3].at("value").is_null());
  // The NaN of the plot is null in JSON, not an invalid token.
  EXPECT_TRUE(records[4].at("plots").at(0).at("series").at(0).at("y").at(1).is_null());
}

TEST_F(ReportTest, EachLineIsOnDiskWhenTheNextTestStarts) {
  std::size_t lines_seen_by_twist = 0;
  reg.at("twist") = FakeTest("twist", {{"k1_Nm_rad", "N m/rad", ""}}, [&](TestContext& ctx) {
    lines_seen_by_twist = read_report(dir / "report.ndjson").size();
    return returns({{"k1_Nm_rad", 2e4}})(ctx);
  });
  (void)run_to_file();
  EXPECT_EQ(lines_seen_by_twist, 3U);  // header, zero's measurement, zero's test record
}

TEST_F(ReportTest, AnAbortedReportKeepsItsRecordsAndEndsInError) {
  std::stop_source source;
  reg.at("twist") =
      FakeTest("twist", {{"k1_Nm_rad", "N m/rad", ""}}, [&](TestContext&) -> TestOutput {
        source.request_stop();
        throw TestError("run aborted");
      });
  const auto records = run_to_file(source.get_token());
  EXPECT_EQ(rejected(records, true), "");
  EXPECT_EQ(records.back().at("verdict").as_string(), "error");
  EXPECT_EQ(records[1].at("record").as_string(), "measurement");
  EXPECT_EQ(records[3].at("record").as_string(), "test_error");
}

TEST_F(ReportTest, AKilledBatteryLeavesAValidPrefixAndATornLineIsDropped) {
  auto records = run_to_file();
  // Cut the file in the middle of the verdict line, as kill -9 during its write would.
  std::ifstream in(dir / "report.ndjson");
  std::stringstream text;
  text << in.rdbuf();
  std::string s = text.str();
  const std::size_t last = s.rfind('\n', s.size() - 2);
  s.resize(last + 10);
  std::ofstream(dir / "report.ndjson", std::ios::trunc) << s;
  const auto partial = read_report(dir / "report.ndjson");
  EXPECT_EQ(partial.size(), records.size() - 1);
  EXPECT_EQ(rejected(partial, false), "");
  EXPECT_EQ(rejected(partial, true), "records");
}

TEST_F(ReportTest, TheSchemaRefusesBadRecordsNamingTheField) {
  const auto good = run_to_file();
  auto bad = good;
  bad[1]["verdict"] = "maybe";
  EXPECT_EQ(rejected(bad, true), "records[1].verdict");
  bad = good;
  bad[1].erase("reason");
  EXPECT_EQ(rejected(bad, true), "records[1].reason");
  bad = good;
  bad[0]["recipe"].as_object()["sha256"] = "abc";
  EXPECT_EQ(rejected(bad, true), "records[0].recipe.sha256");
  bad = good;
  bad[2]["colour"] = 1;
  EXPECT_EQ(rejected(bad, true), "records[2].colour");
  bad = good;
  bad[2]["record"] = "nonsense";
  EXPECT_EQ(rejected(bad, true), "records[2].record");
  bad = good;
  std::swap(bad[0], bad[1]);
  EXPECT_EQ(rejected(bad, true), "records[0].record");
  bad = good;
  bad.push_back(good[1]);
  EXPECT_EQ(rejected(bad, true), "records[5].record");
  EXPECT_EQ(rejected({}, false), "records");
}

TEST_F(ReportTest, AGarbledMiddleLineIsAnError) {
  std::ofstream(dir / "bad.ndjson") << "{\"record\":\"header\"}\nnot json\n{}\n";
  EXPECT_THROW((void)read_report(dir / "bad.ndjson"), std::runtime_error);
}

TEST_F(ReportTest, AnUnwritableReportThrowsNamingTheFile) {
  EXPECT_THROW(ReportWriter(dir / "no" / "such" / "dir" / "r.ndjson"), std::runtime_error);
}

}  // namespace
}  // namespace jointrig::acceptance
