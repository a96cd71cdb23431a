#include "daemon/acceptance/battery.hpp"

#include <gtest/gtest.h>

#include <limits>
#include <sstream>
#include <stdexcept>
#include <stop_token>
#include <string>
#include <utility>
#include <vector>

#include "daemon/engine/experiment_run.hpp"
#include "daemon/plan/plan.hpp"
#include "rigs/profile/profile.hpp"
#include "tests/daemon/acceptance/fake_tests.hpp"

namespace jointrig::acceptance {
namespace {

namespace json = boost::json;
using testing::FakeRegistry;
using testing::FakeTest;
using testing::returns;

constexpr const char* kStepPlan = R"({
  "type": "step", "name": "battery test step", "controller": {"type": "ttc_mnc"},
  "rig": {"environment": {"mode": "none"}}, "duration_s": 0.05,
  "reference": {"type": "step", "amplitude": 1.0, "start_s": 0.01},
  "metrics": {"output": "tau_s_Nm"}})";

// A fake test body that runs a real step on the battery's executor and throws TestError as a
// real test must when its run did not end normally.
TestOutput run_step(TestContext& ctx) {
  const auto plan = for_profile(parse_plan(kStepPlan), ctx.profile);
  const ExperimentResult r = run_experiment(*plan, ctx.profile, ctx.executor);
  if (r.failed) {
    throw TestError(r.reasons.empty() ? "failed" : r.reasons.front(), r.trip);
  }
  TestOutput out;
  out.measurements.push_back({"steps_n", "", 1.0, "ran one step"});
  return out;
}

class BatteryTest : public ::testing::Test {
 protected:
  BatteryTest() : profile(load_profile("default")), executor(profile) {
    reg.add(FakeTest(
        "zero", {{"offset_Nm", "N m", ""}},
        [this](TestContext& ctx) {
          order.emplace_back("zero");
          seen_settings = ctx.settings;
          return returns({{"offset_Nm", 0.01}}, {{"Kt_Nm_A", 0.49}})(ctx);
        },
        true));
    reg.add(
        FakeTest("kt", {{"kt_Nm_A", "N m/A", ""}, {"lin_pct", "%", ""}}, [this](TestContext& ctx) {
          order.emplace_back("kt");
          seen_identified = ctx.identified;
          seen_controller = ctx.controller;
          return returns({{"kt_Nm_A", kt}, {"lin_pct", 1.0}}, {{"Jm_kgm2", 1e-4}})(ctx);
        }));
    reg.add(FakeTest("step", {{"steps_n", "", ""}}, [this](TestContext& ctx) {
      order.emplace_back("step");
      return run_step(ctx);
    }));
  }

  [[nodiscard]] Recipe recipe(const std::string& order_text = "zero kt step") const {
    std::string text = "version = 1\nvariant = \"default\"\ncontroller = \"ttc_mnc\"\n";
    std::istringstream names(order_text);
    for (std::string n; names >> n;) {
      if (n == "zero") {
        text +=
            "[tests.zero]\nsamples = 7\n[tests.zero.offset_Nm]\nunit = \"N m\"\nlow = -0.05\n"
            "high = 0.05\n";
      } else if (n == "kt") {
        text +=
            "[tests.kt.kt_Nm_A]\nunit = \"N m/A\"\nlow = 0.46\nhigh = 0.52\nmarginal = 0.005\n"
            "[tests.kt.lin_pct]\nunit = \"%\"\nhigh = 2.0\n";
      } else if (n == "step") {
        text += "[tests.step.steps_n]\nunit = \"\"\nlow = 1\n";
      }
    }
    return parse_recipe(text, "test.toml", "test", reg.lookup());
  }

  BatteryResult run(const Recipe& r, std::stop_token stop = {}) {
    records.clear();
    const BatteryInput in{
        r, profile, executor, reg.lookup(), {{"serial", "J-1"}}, "test-version", std::move(stop)};
    return run_battery(in, [this](const json::object& rec) { records.push_back(rec); });
  }

  [[nodiscard]] std::vector<std::string> kinds() const {
    std::vector<std::string> k;
    for (const auto& r : records) k.emplace_back(r.at("record").as_string());
    return k;
  }
  [[nodiscard]] const json::object& last() const { return records.back(); }

  RigProfile profile;
  OfflineExecutor executor;
  FakeRegistry reg;
  double kt = 0.49;
  std::vector<std::string> order;
  json::object seen_settings;
  json::object seen_identified;
  std::string seen_controller;
  std::vector<json::object> records;
};

TEST_F(BatteryTest, AllWithinLimitsPassesAndStreamsEveryRecordInOrder) {
  const Recipe r = recipe();
  const BatteryResult res = run(r);
  EXPECT_EQ(res.verdict, BatteryVerdict::pass);
  EXPECT_TRUE(res.reasons.empty());
  EXPECT_EQ(order, (std::vector<std::string>{"zero", "kt", "step"}));
  EXPECT_EQ(kinds(),
            (std::vector<std::string>{"header", "measurement", "test", "measurement", "measurement",
                                      "test", "measurement", "test", "verdict"}));
  const auto& h = records.front();
  EXPECT_EQ(h.at("recipe").at("sha256").as_string(), r.sha256);
  EXPECT_EQ(h.at("serial").as_string(), "J-1");
  EXPECT_EQ(h.at("software_version").as_string(), "test-version");
  EXPECT_EQ(h.at("profile").at("name").as_string(), profile.name);
  const auto& m = records[3];
  EXPECT_EQ(m.at("test").as_string(), "kt");
  EXPECT_EQ(m.at("name").as_string(), "kt_Nm_A");
  EXPECT_EQ(m.at("unit").as_string(), "N m/A");
  EXPECT_DOUBLE_EQ(m.at("value").as_double(), 0.49);
  EXPECT_DOUBLE_EQ(m.at("low").as_double(), 0.46);
  EXPECT_EQ(m.at("verdict").as_string(), "pass");
  EXPECT_EQ(last().at("verdict").as_string(), "pass");
  EXPECT_EQ(last().at("counts").at("pass").as_uint64(), 4U);
  // The settings of [tests.zero], the controller, and what earlier tests identified reach the
  // later tests; the battery merges every identified value.
  EXPECT_EQ(seen_settings.at("samples").as_int64(), 7);
  EXPECT_EQ(seen_controller, "ttc_mnc");
  EXPECT_DOUBLE_EQ(seen_identified.at("Kt_Nm_A").as_double(), 0.49);
  EXPECT_FALSE(seen_identified.contains("Jm_kgm2"));
  EXPECT_EQ(res.identified.size(), 2U);
  // The one real run (0.05 s) is counted in simulated time.
  EXPECT_NEAR(res.sim_time_s, 0.05, profile.period_s);
  EXPECT_NEAR(res.tests[2].sim_time_s, 0.05, profile.period_s);
  EXPECT_EQ(res.tests[0].sim_time_s, 0.0);
}

TEST_F(BatteryTest, TheFileOrderIsTheRunOrder) {
  (void)run(recipe("step kt zero"));
  EXPECT_EQ(order, (std::vector<std::string>{"step", "kt", "zero"}));
}

TEST_F(BatteryTest, InsideTheMarginalBandIsMarginal) {
  kt = 0.518;
  const BatteryResult res = run(recipe());
  EXPECT_EQ(res.verdict, BatteryVerdict::marginal);
  EXPECT_EQ(records[3].at("verdict").as_string(), "marginal");
  EXPECT_EQ(last().at("verdict").as_string(), "marginal");
}

TEST_F(BatteryTest, AFailingMeasurementFailsTheBatteryWhichStillRunsToTheEnd) {
  kt = 0.44;
  const BatteryResult res = run(recipe());
  EXPECT_EQ(res.verdict, BatteryVerdict::fail);
  EXPECT_EQ(order.size(), 3U);
  EXPECT_EQ(records[3].at("verdict").as_string(), "fail");
  EXPECT_EQ(std::string(records[3].at("reason").as_string()),
            "0.44 N m/A is below the minimum 0.46 N m/A");
  ASSERT_EQ(res.reasons.size(), 1U);
  EXPECT_EQ(res.reasons[0], "kt.kt_Nm_A: 0.44 N m/A is below the minimum 0.46 N m/A");
  EXPECT_EQ(last().at("counts").at("fail").as_uint64(), 1U);
}

TEST_F(BatteryTest, AMissingOrNonFiniteValueFails) {
  kt = std::numeric_limits<double>::quiet_NaN();
  reg.at("zero") = FakeTest(
      "zero", {{"offset_Nm", "N m", ""}},
      [](TestContext&) {
        TestOutput out;  // returns no measurement at all
        return out;
      },
      false);
  const BatteryResult res = run(recipe());
  EXPECT_EQ(res.verdict, BatteryVerdict::fail);
  EXPECT_EQ(res.measurements[0].result.status, ExpectStatus::fail);
  EXPECT_EQ(res.measurements[0].detail, "the test did not return this measurement");
  EXPECT_EQ(res.measurements[1].result.status, ExpectStatus::fail);
  EXPECT_TRUE(records[1].at("value").is_null());
}

TEST_F(BatteryTest, AValueInAnotherUnitFails) {
  reg.at("zero") = FakeTest(
      "zero", {{"offset_Nm", "N m", ""}},
      [](TestContext&) {
        TestOutput out;
        out.measurements.push_back({"offset_Nm", "mN m", 10.0, ""});
        return out;
      },
      false);
  const BatteryResult res = run(recipe());
  EXPECT_EQ(res.verdict, BatteryVerdict::fail);
  EXPECT_EQ(res.measurements[0].result.reason,
            "the test gave it in 'mN m', the recipe's unit is 'N m'");
  EXPECT_DOUBLE_EQ(*res.measurements[0].result.value, 10.0);
}

TEST_F(BatteryTest, AFailedGateStopsTheBatteryAsError) {
  reg.at("zero") =
      FakeTest("zero", {{"offset_Nm", "N m", ""}}, returns({{"offset_Nm", 0.5}}), true);
  const BatteryResult res = run(recipe());
  EXPECT_EQ(res.verdict, BatteryVerdict::error);
  EXPECT_EQ(reg.at("kt").runs, 0);
  EXPECT_EQ(reg.at("step").runs, 0);
  EXPECT_EQ(kinds(), (std::vector<std::string>{"header", "measurement", "test", "verdict"}));
  EXPECT_EQ(records[2].at("status").as_string(), "gate_failed");
  EXPECT_EQ(last().at("skipped"), (json::array{"kt", "step"}));
  EXPECT_EQ(res.tests[1].status, TestResult::Status::skipped);
}

TEST_F(BatteryTest, TheSameFailureOutsideAGateDoesNotStop) {
  reg.at("zero") =
      FakeTest("zero", {{"offset_Nm", "N m", ""}}, returns({{"offset_Nm", 0.5}}), false);
  const BatteryResult res = run(recipe());
  EXPECT_EQ(res.verdict, BatteryVerdict::fail);
  EXPECT_EQ(reg.at("step").runs, 1);
}

TEST_F(BatteryTest, ATripIsThatTestsErrorWithTheTripAndEndsTheBattery) {
  reg.at("kt") = FakeTest("kt", {{"kt_Nm_A", "N m/A", ""}, {"lin_pct", "%", ""}},
                          [](TestContext&) -> TestOutput {
                            TripRecord trip;
                            trip.reason = TripReason::torsion_torque_limit;
                            trip.tick = 1234;
                            trip.value = 31.5;
                            throw TestError("tripped: torsion torque", trip);
                          });
  const BatteryResult res = run(recipe());
  EXPECT_EQ(res.verdict, BatteryVerdict::error);
  EXPECT_EQ(kinds(),
            (std::vector<std::string>{"header", "measurement", "test", "test_error", "verdict"}));
  const auto& e = records[3];
  EXPECT_EQ(e.at("test").as_string(), "kt");
  EXPECT_EQ(e.at("reason").as_string(), "tripped: torsion torque");
  EXPECT_EQ(e.at("trip").at("tick").to_number<std::int64_t>(), 1234);
  EXPECT_FALSE(e.at("aborted").as_bool());
  EXPECT_EQ(reg.at("step").runs, 0);
  // What finished before is kept.
  ASSERT_EQ(res.measurements.size(), 1U);
  EXPECT_EQ(res.measurements[0].result.status, ExpectStatus::pass);
  ASSERT_TRUE(res.tests[1].trip.has_value());
  EXPECT_EQ(res.tests[1].status, TestResult::Status::error);
}

TEST_F(BatteryTest, AnyOtherExceptionIsAnErrorToo) {
  reg.at("kt") = FakeTest("kt", {{"kt_Nm_A", "N m/A", ""}, {"lin_pct", "%", ""}},
                          [](TestContext&) -> TestOutput { throw std::runtime_error("boom"); });
  const BatteryResult res = run(recipe());
  EXPECT_EQ(res.verdict, BatteryVerdict::error);
  EXPECT_EQ(records[3].at("reason").as_string(), "the test failed unexpectedly: boom");
  EXPECT_TRUE(records[3].at("trip").is_null());
}

TEST_F(BatteryTest, AnAbortEndsTheRunningRunKeepsTheFinishedAndIsError) {
  std::stop_source source;
  // kt requests the stop as an operator would during its run, then runs a real step: the
  // battery's executor must end that run (aborted) rather than let it run to its end.
  reg.at("kt") =
      FakeTest("kt", {{"kt_Nm_A", "N m/A", ""}, {"lin_pct", "%", ""}}, [&source](TestContext& ctx) {
        source.request_stop();
        EXPECT_TRUE(ctx.stop.stop_requested());
        return run_step(ctx);
      });
  const BatteryResult res = run(recipe(), source.get_token());
  EXPECT_EQ(res.verdict, BatteryVerdict::error);
  EXPECT_EQ(kinds(),
            (std::vector<std::string>{"header", "measurement", "test", "test_error", "verdict"}));
  EXPECT_TRUE(records[3].at("aborted").as_bool());
  EXPECT_LT(res.tests[1].sim_time_s, 0.01);  // the 0.05 s run was cut short
  EXPECT_EQ(reg.at("step").runs, 0);
  EXPECT_EQ(res.measurements.size(), 1U);
  EXPECT_EQ(last().at("skipped"), (json::array{"step"}));
}

TEST_F(BatteryTest, AStopBeforeTheStartRunsNothing) {
  std::stop_source source;
  source.request_stop();
  const BatteryResult res = run(recipe(), source.get_token());
  EXPECT_EQ(res.verdict, BatteryVerdict::error);
  EXPECT_TRUE(order.empty());
  EXPECT_EQ(kinds(), (std::vector<std::string>{"header", "verdict"}));
  EXPECT_EQ(res.reasons.front(), "aborted before zero");
}

}  // namespace
}  // namespace jointrig::acceptance
