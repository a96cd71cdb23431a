#include <gtest/gtest.h>

#include <boost/json.hpp>

#include "tests/daemon/run_cli.hpp"

namespace {

using jointrig::test::run_cli;
using Result = jointrig::test::CliResult;

TEST(CliDesign, PrintsJsonWithGainsAndFrequencies) {
  const Result r =
      run_cli("--json design --profile default --controller dob --option g_dm_rad_s=500");
  ASSERT_EQ(r.status, 0) << r.out;
  const auto v = boost::json::parse(r.out).as_object();
  EXPECT_EQ(v.at("controller").as_string(), "dob");
  EXPECT_DOUBLE_EQ(v.at("gains").at("g_dm_rad_s").to_number<double>(), 500.0);
  EXPECT_GT(v.at("frequencies").at("omega_a_rad_s").to_number<double>(), 280.0);
}

// Table 3.2 from the command line: K_it = 50.06 and f_s = 15.42 within 1 %; K_pt is what (3.20)
// gives (0.294), not the printed 0.030 (rt_core/MISPRINTS.md).
TEST(CliDesign, TtcMncReproducesTable32) {
  const Result r = run_cli("--json design --controller ttc_mnc --poles 350,350,350");
  ASSERT_EQ(r.status, 0) << r.out;
  const auto gains = boost::json::parse(r.out).as_object().at("gains").as_object();
  EXPECT_NEAR(gains.at("K_i1").to_number<double>(), 50.06, 0.01 * 50.06);
  EXPECT_NEAR(gains.at("f_s").to_number<double>(), 15.42, 0.01 * 15.42);
  EXPECT_NEAR(gains.at("K_pt").to_number<double>(), 0.294, 0.005);
}

// Table 2.2 from the command line, within 2 %.
TEST(CliDesign, RrcLtcReproducesTable22) {
  const Result r = run_cli("--json design --controller rrc_ltc");
  ASSERT_EQ(r.status, 0) << r.out;
  const auto v = boost::json::parse(r.out).as_object();
  const auto& gains = v.at("gains").as_object();
  EXPECT_NEAR(gains.at("alpha").to_number<double>(), 11.18, 0.02 * 11.18);
  EXPECT_NEAR(gains.at("K_vf").to_number<double>(), 0.029, 0.02 * 0.029);
  EXPECT_NEAR(gains.at("K_pf").to_number<double>(), 0.034, 0.02 * 0.034);
  EXPECT_NEAR(gains.at("K_if").to_number<double>(), 3.30, 0.02 * 3.30);
  EXPECT_NEAR(v.at("frequencies").at("H_r").to_number<double>(), 2.20, 0.02 * 2.20);
}

TEST(CliDesign, BadPolesExitTwoNamingPoles) {
  for (const char* poles : {"350,350", "350,-350,350", "350,0,350", "350,nan,350"}) {
    const Result r = run_cli(std::string("--json design --controller ttc_mnc --poles ") + poles);
    EXPECT_EQ(r.status, 2) << poles;
    EXPECT_NE(r.out.find("poles"), std::string::npos) << r.out;
  }
}

TEST(CliDesign, UnknownControllerExitsTwoNamingTheField) {
  const Result r = run_cli("--json design --controller bogus");
  EXPECT_EQ(r.status, 2);
  EXPECT_NE(r.out.find("controller.type"), std::string::npos) << r.out;
}

TEST(CliDesign, BadOptionExitsTwoNamingTheOption) {
  Result r = run_cli("--json design --controller dob --option g_dm_rad_s=-3");
  EXPECT_EQ(r.status, 2);
  EXPECT_NE(r.out.find("g_dm_rad_s"), std::string::npos) << r.out;
  r = run_cli("--json design --controller dob --option wrong=3");
  EXPECT_EQ(r.status, 2);
  EXPECT_NE(r.out.find("controller.options.wrong"), std::string::npos) << r.out;
  r = run_cli("--json design --controller dob --option g_dm_rad_s=abc");
  EXPECT_EQ(r.status, 2);
}

TEST(CliDesign, InvalidProfileExitsTwo) {
  const Result r = run_cli("--json design --controller dob --profile /nonexistent.toml");
  EXPECT_EQ(r.status, 2);
  EXPECT_NE(r.out.find("nonexistent"), std::string::npos) << r.out;
}

TEST(CliDesign, MissingRequiredOptionExitsTwo) {
  EXPECT_EQ(run_cli("design").status, 2);
}

}  // namespace
