#include "daemon/acceptance/acceptance_run.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

#include "daemon/acceptance/certificate.hpp"
#include "daemon/acceptance/identified_model.hpp"
#include "daemon/acceptance/report.hpp"
#include "rigs/profile/profile.hpp"
#include "rt_core/core/field_error.hpp"
#include "tests/daemon/acceptance/fake_tests.hpp"

namespace jointrig::acceptance {
namespace {

namespace fs = std::filesystem;
namespace json = boost::json;
using testing::FakeRegistry;
using testing::FakeTest;

std::string slurp(const fs::path& p) {
  std::ifstream in(p);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

class AcceptanceRunTest : public ::testing::Test {
 protected:
  AcceptanceRunTest()
      : dir(fs::temp_directory_path() / ("jointrig_accept_run_" + std::to_string(::getpid()))),
        profile(load_profile("default")),
        profile_toml(profile_text("default")),
        executor(profile) {
    fs::create_directories(dir);
    reg.add(FakeTest("kt", {{"kt_Nm_A", "N m/A", ""}}, [this](TestContext&) {
      TestOutput out;
      out.measurements.push_back({"kt_Nm_A", "N m/A", kt, "fake"});
      out.identified["Kt_Nm_A"] = kt;
      out.identified["Jm_kgm2"] = 1.5e-4;
      out.plots.push_back({"frf",
                           "A <b>plot</b>",
                           "frequency [Hz]",
                           "magnitude [dB]",
                           {{"measured", {1, 10, 100, 1000}, {0, -3, -20, -40}},
                            {"model", {1, 10, 100, 1000}, {0, -2, -21, -41}}}});
      return out;
    }));
    recipe = parse_recipe(
        "version = 1\nvariant = \"default\"\ncontroller = \"ttc_mnc\"\n"
        "[tests.kt]\nturns = 2\n[tests.kt.kt_Nm_A]\nunit = \"N m/A\"\n"
        "low = 0.46\nhigh = 0.52\n",
        "r.toml", "r", reg.lookup());
  }
  ~AcceptanceRunTest() override { fs::remove_all(dir); }

  AcceptanceOutcome accept(const std::string& serial, double kt_value) {
    kt = kt_value;
    return run_acceptance({recipe,
                           profile,
                           profile_toml,
                           executor,
                           reg.lookup(),
                           json::object{{"serial", serial}},
                           "test",
                           {},
                           dir / serial,
                           {}});
  }

  fs::path dir;
  RigProfile profile;
  std::string profile_toml;
  OfflineExecutor executor;
  FakeRegistry reg;
  Recipe recipe;
  double kt = 0.49;
};

TEST_F(AcceptanceRunTest, WritesTheReportCertificateAndALoadableIdentifiedModel) {
  const AcceptanceOutcome o = accept("J-1", 0.49);
  EXPECT_EQ(o.result.verdict, BatteryVerdict::pass);
  EXPECT_EQ(o.report, dir / "J-1" / "report.ndjson");
  const auto records = read_report(o.report);
  EXPECT_EQ(records.size(), o.records.size());
  validate_report(records, true);
  EXPECT_EQ(slurp(o.certificate), certificate_html(records));
  // The identified model is a rig profile that --profile loads, with the identified values in
  // [sim.plant] and the nominal profile elsewhere.
  ASSERT_TRUE(o.identified_error.empty()) << o.identified_error;
  const RigProfile twin = load_profile(o.identified.string());
  EXPECT_EQ(twin.name, profile.name + "-J-1");
  EXPECT_DOUBLE_EQ(twin.sim.plant.Jm_kgm2, 1.5e-4);
  EXPECT_DOUBLE_EQ(twin.sim.plant.Kt_Nm_A, 0.49);
  EXPECT_DOUBLE_EQ(twin.sim.plant.Ks_Nm_rad, profile.sim.plant.Ks_Nm_rad);
  EXPECT_DOUBLE_EQ(twin.plant.Jm_kgm2, profile.plant.Jm_kgm2);  // the design model is nominal
  EXPECT_EQ(twin.period_s, profile.period_s);
  EXPECT_NE(twin.description.find(recipe.sha256), std::string::npos);
}

TEST_F(AcceptanceRunTest, AnIdentifiedKeyTheProfileDoesNotKnowIsNamed) {
  try {
    (void)identified_profile_toml(profile_toml, profile, {{"bogus_kgm2", 1.0}}, "J", "h");
    FAIL() << "wrote an unknown [sim.plant] key";
  } catch (const FieldError& e) {
    EXPECT_EQ(e.field(), "identified.bogus_kgm2") << e.what();
  }
  try {
    (void)identified_profile_toml(profile_toml, profile, {{"Jm_kgm2", -1.0}}, "J", "h");
    FAIL() << "wrote a negative inertia";
  } catch (const FieldError& e) {
    EXPECT_EQ(e.field(), "identified.Jm_kgm2") << e.what();
  }
  try {
    (void)identified_profile_toml(profile_toml, profile, {{"Jm_kgm2", "x"}}, "J", "h");
    FAIL() << "wrote a string";
  } catch (const FieldError& e) {
    EXPECT_EQ(e.field(), "identified.Jm_kgm2") << e.what();
  }
}

TEST_F(AcceptanceRunTest, GoldenLimitsAreTheMeanPlusMinusSigmaStandardDeviations) {
  std::vector<std::pair<std::string, std::vector<json::object>>> reports;
  const std::vector<double> kts = {0.48, 0.49, 0.50};
  for (std::size_t i = 0; i < kts.size(); ++i) {
    const std::string serial = "G-" + std::to_string(i);
    reports.emplace_back(serial, read_report(accept(serial, kts[i]).report));
  }
  const Recipe g = golden_recipe(recipe, reports, 4.0, "1+golden");
  // mean 0.49, sample standard deviation 0.01
  const auto& l = g.tests.at(0).measures.at(0).limits;
  EXPECT_NEAR(*l.min, 0.49 - 0.04, 1e-12);
  EXPECT_NEAR(*l.max, 0.49 + 0.04, 1e-12);
  EXPECT_EQ(g.version, "1+golden");
  EXPECT_EQ(g.tests.at(0).settings.at("turns").as_int64(), 2);  // the base recipe's settings
  // It is a recipe that reads back.
  const Recipe back = parse_recipe(recipe_toml(g), "g.toml", "g", reg.lookup());
  EXPECT_NEAR(*back.tests.at(0).measures.at(0).limits.max, 0.53, 1e-12);

  const auto field = [&](const auto& reps, double sigma) -> std::string {
    try {
      (void)golden_recipe(recipe, reps, sigma, "v");
    } catch (const FieldError& e) {
      return e.field();
    }
    return "";
  };
  EXPECT_EQ(field(reports, 0.0), "--sigma");
  EXPECT_EQ(field(reports, std::nan("")), "--sigma");
  EXPECT_EQ(field(decltype(reports)(reports.begin(), reports.begin() + 1), 4.0), "--from-golden");
  auto other = reports;
  other[1].second[0]["recipe"].as_object()["sha256"] = std::string(64, 'a');
  EXPECT_EQ(field(other, 4.0), "--from-golden");
  auto missing = reports;
  missing[2].second[1]["value"] = nullptr;
  EXPECT_EQ(field(missing, 4.0), "--from-golden");
}

TEST(Certificate, ShowsEverythingEscapedWithInlinePlotsAndNoNetwork) {
  std::vector<json::object> records;
  for (const char* line : {
           R"({"record":"header","serial":"J<1>","joint":{"serial":"J<1>","firmware":"fw 1.2"},
               "recipe":{"name":"default","version":"1","variant":"v","controller":"ttc_mnc",
                         "sha256":"cccccccccccccccccccccccccccccccccccccccccccccccccccccccccccccccc",
                         "source":"r.toml"},
               "software_version":"9.9","profile":{"name":"default","source":"builtin:default"},
               "started_at":"2026-12-22T00:00:00Z"})",
           R"({"record":"measurement","test":"kt","name":"kt_Nm_A","unit":"N m/A","value":0.44,
               "low":0.46,"high":0.52,"marginal":null,"verdict":"fail",
               "reason":"0.44 N m/A is below the minimum 0.46 N m/A",
               "detail":"<script>x</script>"})",
           R"({"record":"test","test":"kt","plots":[{"id":"frf","title":"FRF",
               "x_label":"f [Hz]","y_label":"|G| [dB]",
               "series":[{"name":"measured","x":[1,10,100,1000],"y":[0,null,-20,-40]}]}]})",
           R"({"record":"verdict","verdict":"fail",
               "reasons":["kt.kt_Nm_A: 0.44 N m/A is below the minimum 0.46 N m/A"],
               "finished_at":"2026-12-22T00:00:01Z","wall_time_s":1.0,"sim_time_s":300.0})"}) {
    records.push_back(json::parse(line).as_object());
  }
  const std::string html = certificate_html(records);
  for (const char* want :
       {"J&lt;1&gt;", "fw 1.2", "cccccccccccccccccccccccccccccccccccccccccccccccc", "9.9",
        "kt_Nm_A", "0.44", "0.46", "0.52", "N m/A", "FAIL", "&lt;script&gt;", "<svg", "<polyline",
        "f [Hz] (log)", "@media print", "Approved by"}) {
    EXPECT_NE(html.find(want), std::string::npos) << want;
  }
  EXPECT_EQ(html.find("<script"), std::string::npos);
  EXPECT_EQ(html.find("src="), std::string::npos);
  EXPECT_EQ(html.find("href="), std::string::npos);
  EXPECT_EQ(html.find("@import"), std::string::npos);
  // The null point breaks the line: two polylines for one series.
  std::size_t lines = 0;
  for (std::size_t p = html.find("<polyline"); p != std::string::npos;
       p = html.find("<polyline", p + 1)) {
    ++lines;
  }
  EXPECT_EQ(lines, 2U);
  // A report that did not finish says so.
  const std::string partial = certificate_html({records[0], records[1]});
  EXPECT_NE(partial.find("INCOMPLETE"), std::string::npos);
  EXPECT_THROW((void)certificate_html({records[1]}), std::invalid_argument);
}

}  // namespace
}  // namespace jointrig::acceptance
