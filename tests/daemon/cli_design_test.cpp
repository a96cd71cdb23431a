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
