// Honest verdicts (issue 11): every experiment type fails on a trip, an unstable point or a
// failed expectation, in `jointrig run`'s exit status, its text and its JSON; expectations are
// validated naming the field; daemon/expectations' PASS / MARGINAL / FAIL rule.

#include <gtest/gtest.h>

#include <boost/json.hpp>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <string>

#include "daemon/plan/expectations.hpp"
#include "rt_core/core/field_error.hpp"
#include "tests/daemon/cli/run_cli.hpp"
#include "tests/support/files.hpp"

namespace jointrig {
namespace {

namespace fs = std::filesystem;
namespace json = boost::json;
using test::read_file;
using test::run_cli;

std::string source(const std::string& rel) {
  return std::string(std::getenv("JOINTRIG_SOURCE_DIR")) + "/" + rel;
}

fs::path write_plan(const std::string& name, const json::value& plan) {
  fs::path p = fs::path(testing::TempDir()) / ("jointrig_verdict_" + name + ".json");
  std::ofstream(p) << json::serialize(plan);
  return p;
}

json::object plan_file(const std::string& rel) {
  return json::parse(read_file(source(rel))).as_object();
}

// rrc_ltc at 5.0 and 5.5 K_en on the analysis' linear plant (no D_s, no D_e): Fig. 2.20.
json::object ideal_rrc_sweep() {
  json::object p = plan_file("rigs/plans/ke_sweep_rrc.json");
  p["rig"] = json::parse(R"({"ideal": true, "plant": {"Ds_Nms_rad": 0},
      "environment": {"mode": "bilateral", "theta_c_rad": 0, "De_Nms_rad": 0}})");
  p["points"].as_array().push_back(json::parse(R"({"Ke_Nm_rad": 2592, "Ken_Nm_rad": 2592})"));
  return p;
}

TEST(Verdict, ATrippingKeSweepFailsAndRecordsTheTripOnItsPoint) {
  const auto r = run_cli("run --json " + write_plan("sweep_trip", ideal_rrc_sweep()).string());
  ASSERT_EQ(r.status, 1) << r.out;
  const auto doc = json::parse(r.out).as_object();
  EXPECT_TRUE(doc.at("failed").as_bool());
  EXPECT_FALSE(doc.at("verdict").at("passed").as_bool());
  const auto& points = doc.at("metrics").at("points").as_array();
  ASSERT_EQ(points.size(), 3u);
  EXPECT_TRUE(points[0].at("stable").as_bool()) << points[0];
  EXPECT_FALSE(points[0].as_object().contains("trip")) << points[0];
  // The 5.5 K_en point trips on the growing oscillation, with its reason, tick and value.
  const auto& trip = points[1].at("trip").as_object();
  EXPECT_EQ(trip.at("reason").as_string(), "instability");
  EXPECT_GT(trip.at("tick").to_number<std::int64_t>(), 0);
  EXPECT_GT(trip.at("value").as_double(), 0.0);
  EXPECT_FALSE(points[1].at("stable").as_bool());
  EXPECT_EQ(points[1].at("end").as_string(), "tripped: instability");
  // The growth rate of Fig. 2.20's unstable loop, |z| = 1.0005 at 8 kHz: about 4 1/s.
  EXPECT_NEAR(points[1].at("growth_rate_1_s").as_double(), 4.0, 0.5);
  // The experiment's own trip is the same record.
  EXPECT_EQ(doc.at("trip"), points[1].at("trip"));
  // The point after it did not run, and says so.
  EXPECT_TRUE(points[2].at("stable").is_null());
  EXPECT_EQ(points[2].at("end").as_string(), "not run: the rig tripped at an earlier point");
  const auto& reasons = doc.at("verdict").at("reasons").as_array();
  ASSERT_GE(reasons.size(), 1u);
  EXPECT_NE(
      std::string(reasons[0].as_string()).find("point 2 (K_e/K_en 5.5): tripped: instability"),
      std::string::npos)
      << reasons;
  // The text says FAILED, with the reason.
  const auto text = run_cli("run " + write_plan("sweep_trip", ideal_rrc_sweep()).string());
  EXPECT_EQ(text.status, 1);
  EXPECT_NE(text.out.find(": FAILED\n"), std::string::npos) << text.out;
  EXPECT_NE(text.out.find("FAILED: point 2 (K_e/K_en 5.5): tripped: instability at tick"),
            std::string::npos)
      << text.out;
}

TEST(Verdict, AnUnstableKeSweepPointFailsWithoutATrip) {
  json::object p = ideal_rrc_sweep();
  p["safety"] = json::parse(R"({"instability_trip": false})");
  p["duration_s"] = 0.5;  // the oscillation grows e^(4 x 0.4): it stays below the limits
  p["points"].as_array().pop_back();
  const auto r = run_cli("run --json " + write_plan("sweep_unstable", p).string());
  ASSERT_EQ(r.status, 1) << r.out;
  const auto doc = json::parse(r.out).as_object();
  const auto& points = doc.at("metrics").at("points").as_array();
  EXPECT_FALSE(points[1].at("stable").as_bool()) << points[1];
  EXPECT_TRUE(doc.at("trip").is_null()) << doc.at("trip");
  const auto& reasons = doc.at("verdict").at("reasons").as_array();
  ASSERT_EQ(reasons.size(), 1u) << reasons;
  EXPECT_EQ(std::string(reasons[0].as_string()).rfind("point 2 (K_e/K_en 5.5): unstable", 0), 0u)
      << reasons;
}

// One numbering for people: the reasons, the expectations' text and `jointrig run`'s point lines
// number points from 1; the API's `point` is the index into metrics.points (from 0).
TEST(Verdict, KeSweepPointsAreNumberedFromOneInTextAndFromZeroAsTheApiIndex) {
  json::object p = ideal_rrc_sweep();
  p["safety"] = json::parse(R"({"instability_trip": false})");
  p["duration_s"] = 0.5;
  p["points"].as_array().pop_back();  // 5.0 (stable) and 5.5 (unstable) K_en
  p["expect"] = json::parse(R"({"peak_torsion_torque_Nm": {"max": 1e-9}})");
  const fs::path file = write_plan("sweep_numbers", p);
  const auto r = run_cli("run --json " + file.string());
  ASSERT_EQ(r.status, 1) << r.out;
  const auto doc = json::parse(r.out).as_object();
  const auto& ex = doc.at("expectations").as_array();
  ASSERT_EQ(ex.size(), 2u) << ex;
  EXPECT_EQ(ex[0].at("point").to_number<int>(), 0);
  EXPECT_EQ(ex[1].at("point").to_number<int>(), 1);
  std::string reasons;
  for (const auto& x : doc.at("verdict").at("reasons").as_array()) {
    reasons += std::string(x.as_string()) + "\n";
  }
  EXPECT_NE(reasons.find("point 1 (K_e/K_en 5): expect.peak_torsion_torque_Nm"), std::string::npos)
      << reasons;
  EXPECT_NE(reasons.find("point 2 (K_e/K_en 5.5): unstable"), std::string::npos) << reasons;
  EXPECT_NE(reasons.find("point 2 (K_e/K_en 5.5): expect.peak_torsion_torque_Nm"),
            std::string::npos)
      << reasons;
  EXPECT_EQ(reasons.find("point 0"), std::string::npos) << reasons;
  const auto text = run_cli("run " + file.string());
  EXPECT_EQ(text.status, 1);
  EXPECT_NE(text.out.find("FAIL expect.peak_torsion_torque_Nm (point 1): "), std::string::npos)
      << text.out;
  EXPECT_NE(text.out.find("FAIL expect.peak_torsion_torque_Nm (point 2): "), std::string::npos)
      << text.out;
  EXPECT_NE(text.out.find("  - point 1: "), std::string::npos) << text.out;
  EXPECT_NE(text.out.find("  - point 2: "), std::string::npos) << text.out;
  EXPECT_EQ(text.out.find("(point 0)"), std::string::npos) << text.out;
}

TEST(Verdict, ExpectationsGivePassAndFailWithTheLimit) {
  json::object p = plan_file("rigs/plans/step.json");
  p["expect"] = json::parse(R"({"overshoot_pct": {"max": 50},
                                "settling_time_s": {"max": 1e-4},
                                "rise_time_s": {"min": 0, "max": 2, "marginal": 0.5}})");
  const auto r = run_cli("run --json " + write_plan("expect", p).string());
  ASSERT_EQ(r.status, 1) << r.out;
  const auto doc = json::parse(r.out).as_object();
  const auto& ex = doc.at("expectations").as_array();
  ASSERT_EQ(ex.size(), 3u);
  const auto& metrics = doc.at("metrics").as_object();
  for (const auto& e : ex) {
    const auto& o = e.as_object();
    EXPECT_EQ(o.at("value"), metrics.at(o.at("metric").as_string())) << o;
    EXPECT_TRUE(o.at("point").is_null());
  }
  EXPECT_EQ(ex[0].at("metric").as_string(), "overshoot_pct");
  EXPECT_EQ(ex[0].at("unit").as_string(), "%");
  EXPECT_EQ(ex[0].at("status").as_string(), "pass");
  EXPECT_EQ(ex[0].at("max").as_double(), 50.0);
  EXPECT_EQ(ex[1].at("status").as_string(), "fail");
  EXPECT_FALSE(ex[1].at("passed").as_bool());
  EXPECT_EQ(ex[1].at("unit").as_string(), "s");
  EXPECT_NE(std::string(ex[1].at("reason").as_string()).find("is above the maximum 0.0001 s"),
            std::string::npos)
      << ex[1];
  EXPECT_EQ(ex[2].at("status").as_string(), "marginal");  // a rise time below 0.5 s
  EXPECT_TRUE(ex[2].at("passed").as_bool());
  const auto& reasons = doc.at("verdict").at("reasons").as_array();
  ASSERT_EQ(reasons.size(), 1u) << reasons;
  EXPECT_EQ(std::string(reasons[0].as_string()).rfind("expect.settling_time_s: ", 0), 0u);
  const auto text = run_cli("run " + write_plan("expect", p).string());
  EXPECT_EQ(text.status, 1);
  EXPECT_NE(text.out.find("  PASS expect.overshoot_pct: "), std::string::npos) << text.out;
  EXPECT_NE(text.out.find("  FAIL expect.settling_time_s: "), std::string::npos) << text.out;
  EXPECT_NE(text.out.find("  MARGINAL expect.rise_time_s: "), std::string::npos) << text.out;

  // Met expectations pass: exit 0.
  p["expect"] = json::parse(R"({"overshoot_pct": {"max": 50}, "settling_time_s": {"max": 1}})");
  const auto ok = run_cli("run --json " + write_plan("expect_ok", p).string());
  EXPECT_EQ(ok.status, 0) << ok.out;
  EXPECT_TRUE(json::parse(ok.out).at("verdict").at("passed").as_bool());
}

TEST(Verdict, BadExpectationsExitTwoNamingTheField) {
  struct Case {
    std::string plan;
    std::string expect;
    std::string field;
  };
  const Case cases[] = {
      {"step", R"({"overshoot": {"max": 5}})", "expect.overshoot"},
      {"step", R"({"overshoot_pct": {"min": 6, "max": 5}})", "expect.overshoot_pct.max"},
      {"step", R"({"overshoot_pct": {}})", "expect.overshoot_pct"},
      {"step", R"({"overshoot_pct": {"max": "5"}})", "expect.overshoot_pct.max"},
      {"step", R"({"overshoot_pct": {"max": 5, "marginal": -1}})", "expect.overshoot_pct.marginal"},
      {"step", R"({"overshoot_pct": {"max": 5, "maximum": 6}})", "expect.overshoot_pct.maximum"},
      // A metric of another type.
      {"frf", R"({"overshoot_pct": {"max": 5}})", "expect.overshoot_pct"},
      {"backdrive", R"({"settling_time_s": {"max": 5}})", "expect.settling_time_s"},
  };
  for (const auto& c : cases) {
    json::object p = plan_file("rigs/plans/" + c.plan + ".json");
    p["expect"] = json::parse(c.expect);
    const auto r = run_cli("run --json " + write_plan("bad_expect", p).string());
    EXPECT_EQ(r.status, 2) << c.expect << ": " << r.out;
    const auto err = json::parse(r.out).at("error").as_object();
    EXPECT_EQ(err.at("field").as_string(), c.field) << c.expect << ": " << r.out;
  }
}

TEST(Expectations, PassMarginalAndFailWithTheLimitAndUnit) {
  ExpectLimits l;
  l.min = 1.0;
  l.max = 3.0;
  l.marginal = 0.25;
  EXPECT_EQ(evaluate("settling_time_s", l, 2.0).status, ExpectStatus::pass);
  EXPECT_EQ(evaluate("settling_time_s", l, 2.9).status, ExpectStatus::marginal);
  EXPECT_EQ(evaluate("settling_time_s", l, 1.1).status, ExpectStatus::marginal);
  EXPECT_TRUE(evaluate("settling_time_s", l, 1.1).passed());
  const auto above = evaluate("settling_time_s", l, 3.5);
  EXPECT_EQ(above.status, ExpectStatus::fail);
  EXPECT_EQ(above.reason, "3.5 s is above the maximum 3 s");
  EXPECT_EQ(evaluate("settling_time_s", l, 0.5).reason, "0.5 s is below the minimum 1 s");
  EXPECT_EQ(evaluate("settling_time_s", l, std::nullopt).status, ExpectStatus::fail);
  EXPECT_EQ(evaluate("settling_time_s", l, std::nan("")).status, ExpectStatus::fail);
  // Limits are inclusive.
  EXPECT_EQ(evaluate("x", ExpectLimits{std::nullopt, 3.0, 0.0}, 3.0).status, ExpectStatus::pass);
  EXPECT_EQ(metric_unit("overshoot_pct"), "%");
  EXPECT_EQ(metric_unit("growth_rate_1_s"), "1/s");
  EXPECT_EQ(metric_unit("oscillation_frequency_rad_s"), "rad/s");
  EXPECT_EQ(metric_unit("residual_rms_rad_s2"), "rad/s^2");
  EXPECT_EQ(metric_unit("peak_torsion_torque_Nm"), "N m");
  EXPECT_EQ(metric_unit("Ks_Nm_rad"), "N m/rad");
  EXPECT_EQ(metric_unit("gbf_low_db"), "dB");
  EXPECT_EQ(metric_unit("gbf_low_kgm2_inv"), "1/(kg m^2)");
  EXPECT_EQ(metric_unit("restitution"), "");
  // Compound suffixes: the longest one the name ends with, not its last part.
  EXPECT_EQ(metric_unit("kt_Nm_A"), "N m/A");
  EXPECT_EQ(metric_unit("viscous_Nms_rad"), "N m s/rad");
  EXPECT_EQ(metric_unit("ds_Nms_rad"), "N m s/rad");
  EXPECT_EQ(metric_unit("jm_kgm2"), "kg m^2");
  EXPECT_EQ(metric_unit("stiffness_k1_Nm_rad"), "N m/rad");
  EXPECT_EQ(metric_unit("omega_a_rad_s"), "rad/s");
  EXPECT_EQ(metric_unit("impulse_Nms"), "N m s");
  EXPECT_EQ(metric_unit("ke_phase_margin_deg"), "deg");
  EXPECT_EQ(metric_unit("smallest_gain_margin_dB"), "dB");
  EXPECT_EQ(metric_unit("current_zero_A"), "A");
  EXPECT_EQ(metric_unit("_A"), "");  // a suffix alone is no unit
  EXPECT_EQ(evaluate("kt_Nm_A", ExpectLimits{0.4, 0.6, 0.0}, 0.7).reason.find("N m/A") !=
                std::string::npos,
            true);
  // check_limits names the field.
  try {
    check_limits(ExpectLimits{2.0, 1.0, 0.0}, "expect.x");
    ADD_FAILURE() << "min > max accepted";
  } catch (const FieldError& e) {
    EXPECT_EQ(e.field(), "expect.x.max");
  }
  EXPECT_THROW(check_limits(ExpectLimits{}, "expect.x"), FieldError);
  EXPECT_THROW(check_limits(ExpectLimits{0.0, 1.0, 0.5}, "expect.x"), FieldError);
}

}  // namespace
}  // namespace jointrig
