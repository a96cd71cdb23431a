#include <gtest/gtest.h>

#include <boost/json.hpp>
#include <filesystem>
#include <fstream>
#include <string>

#include "tests/daemon/cli/run_cli.hpp"
#include "tests/support/files.hpp"

namespace {

namespace fs = std::filesystem;

using jointrig::test::read_file;
using jointrig::test::run_cli;
using Result = jointrig::test::CliResult;

std::string source(const std::string& rel) {
  return std::string(std::getenv("JOINTRIG_SOURCE_DIR")) + "/" + rel;
}

fs::path fresh_dir(const std::string& name) {
  fs::path d = fs::path(testing::TempDir()) / ("jointrig_run_" + name);
  fs::remove_all(d);
  return d;
}

fs::path write_plan(const std::string& name, const std::string& text) {
  fs::path p = fs::path(testing::TempDir()) / ("jointrig_plan_" + name + ".json");
  std::ofstream(p) << text;
  return p;
}

TEST(CliRun, RunsAPlanAndWritesSamplesAndMetrics) {
  const fs::path out = fresh_dir("step");
  const Result r =
      run_cli("run " + source("rigs/plans/step.json") + " --out " + out.string() + " --json");
  ASSERT_EQ(r.status, 0) << r.out;
  const auto doc = boost::json::parse(r.out).as_object();
  EXPECT_EQ(doc.at("type").as_string(), "step");
  EXPECT_EQ(doc.at("controller").as_string(), "ttc_mnc");
  EXPECT_TRUE(doc.at("metrics").at("stable").as_bool());
  EXPECT_EQ(boost::json::parse(read_file(out / "metrics.json")), boost::json::value(doc));
  std::ifstream csv(out / "samples.csv");
  std::string header;
  std::getline(csv, header);
  EXPECT_EQ(header.rfind("t_s,ref,", 0), 0u) << header;
  EXPECT_NE(header.find("tau_s_Nm"), std::string::npos);
  EXPECT_NE(header.find("sim.tau_e_Nm"), std::string::npos);
  int rows = 0;
  for (std::string line; std::getline(csv, line);) ++rows;
  EXPECT_EQ(rows, 2800);  // 0.35 s at 8 kHz
}

TEST(CliRun, TheSamePlanGivesByteIdenticalSamples) {
  const fs::path a = fresh_dir("same_a");
  const fs::path b = fresh_dir("same_b");
  const std::string plan = source("rigs/plans/contact.json");
  ASSERT_EQ(run_cli("run " + plan + " --out " + a.string()).status, 0);
  ASSERT_EQ(run_cli("run " + plan + " --out " + b.string()).status, 0);
  const std::string sa = read_file(a / "samples.csv");
  EXPECT_GT(sa.size(), 100000u);
  EXPECT_EQ(sa, read_file(b / "samples.csv"));
}

TEST(CliRun, BadPlansExitTwoNamingTheFieldAndWriteNothing) {
  const std::string good = read_file(source("rigs/plans/step.json"));
  struct Case {
    std::string name;
    std::string from;
    std::string to;
    std::string field;
  };
  const Case cases[] = {
      {"type", R"("type": "step")", R"("type": "spin")", "type"},
      {"controller", R"("type": "ttc_mnc")", R"("type": "pid")", "controller.type"},
      {"field", R"("duration_s": 0.35)", R"("duration_s": 0.35, "durashun": 1)", "durashun"},
      {"negative", R"("duration_s": 0.35)", R"("duration_s": -0.35)", "duration_s"},
      {"nonfinite", R"("amplitude": 4.0)", R"("amplitude": 1e999)", "reference.amplitude"},
      {"limit", R"("amplitude": 4.0)", R"("amplitude": 31.0)", "reference.amplitude"},
      {"option", R"({"type": "ttc_mnc"})", R"({"type": "ttc_mnc", "options": {"gdm": 1}})",
       "controller.options.gdm"},
  };
  for (const auto& c : cases) {
    std::string text = good;
    const auto at = text.find(c.from);
    ASSERT_NE(at, std::string::npos) << c.name;
    text.replace(at, c.from.size(), c.to);
    const fs::path out = fresh_dir("bad_" + c.name);
    const Result r =
        run_cli("run " + write_plan(c.name, text).string() + " --out " + out.string() + " --json");
    EXPECT_EQ(r.status, 2) << c.name << ": " << r.out;
    const auto err = boost::json::parse(r.out).at("error").as_object();
    EXPECT_EQ(err.at("field").as_string(), c.field) << c.name << ": " << r.out;
    EXPECT_EQ(std::string(err.at("message").as_string()).rfind(c.field + ": ", 0), 0u) << r.out;
    EXPECT_FALSE(fs::exists(out)) << c.name;
  }
  EXPECT_EQ(run_cli("run /nonexistent/plan.json --json").status, 2);
  // The field is the error's, not what its message starts with (here the plan's file name).
  const Result missing = run_cli("run nowhere.json --json");
  EXPECT_EQ(missing.status, 2);
  const auto missing_error = boost::json::parse(missing.out).at("error");
  EXPECT_EQ(missing_error.at("field").as_string(), "plan") << missing.out;
  EXPECT_EQ(missing_error.at("message").as_string(), "nowhere.json: cannot read the plan");
  EXPECT_EQ(
      run_cli("run " + source("rigs/plans/step.json") + " --profile /nonexistent.toml").status, 2);
}

TEST(CliRun, AnExperimentStoppedByALimitExitsOne) {
  // The TTC is designed for the free joint: against a stiff wall it oscillates until the
  // supervisor stops it (the discrete linear model of the loop is unstable there too).
  std::string text = read_file(source("rigs/plans/step.json"));
  text.replace(text.find(R"({"mode": "none"})"), 16, R"({"mode": "bilateral"})");
  // The pre-run check refuses it (exit 2); run anyway, it is the supervisor that stops it.
  const std::string plan = write_plan("unstable", text).string();
  EXPECT_EQ(run_cli("run " + plan + " --json").status, 2);
  const Result r = run_cli("run " + plan + " --override-stability --json");
  EXPECT_EQ(r.status, 1) << r.out;
  const auto doc = boost::json::parse(r.out).as_object();
  EXPECT_TRUE(doc.at("failed").as_bool());
  // The supervisor trips on the growing oscillation or, at the latest, on the torque limit.
  const std::string end(doc.at("metrics").at("end").as_string());
  EXPECT_TRUE(end == "tripped: instability" || end == "tripped: torsion_torque_limit") << end;
  EXPECT_FALSE(doc.at("metrics").at("stable").as_bool());
}

}  // namespace
