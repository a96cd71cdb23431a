#include <gtest/gtest.h>

#include <boost/json.hpp>
#include <sstream>
#include <vector>

#include "tests/daemon/cli/run_cli.hpp"

namespace {

using jointrig::test::run_cli;

void expect_bad_input(const std::string& args, const std::string& option) {
  const auto r = run_cli("--json analyze --controller dob " + args);
  EXPECT_EQ(r.status, 2) << args << "\n" << r.out;
  EXPECT_NE(r.out.find(option), std::string::npos) << args << "\n" << r.out;
}

TEST(CliAnalyze, BadInputExitsTwoNamingTheOption) {
  expect_bad_input("--what nyquist", "--what");
  expect_bad_input("--what bode --w-min 100 --w-max 10", "--w-max");  // inverted
  expect_bad_input("--what bode --w-min 10 --w-max 10", "--w-max");   // empty
  expect_bad_input("--what bode --w-min 0", "--w-min");
  expect_bad_input("--what bode --w-min -5", "--w-min");
  expect_bad_input("--what bode --points 1", "--points");
  expect_bad_input("--what margins --ke-ratio 0", "--ke-ratio");
  expect_bad_input("--what margins --ke-ratio 1 --ke-ratio -2", "--ke-ratio");
  expect_bad_input("--what bode --discrete --w-max 1e6", "--w-max");  // above Nyquist at 8 kHz
  expect_bad_input("--what poles --csv", "--csv");
  expect_bad_input("--what bode --cut nowhere", "--cut");
  expect_bad_input("--what bode --option g_dm_rad_s=-1", "g_dm_rad_s");
  expect_bad_input("--what poles --free-load --ke-ratio 2", "--free-load");
  // 0 is a value, not "unset": the default is the option left out.
  expect_bad_input("--what bode --w-max 0", "--w-max");
  expect_bad_input("--what bode --w-max -1e3", "--w-max");
  expect_bad_input("--what bode --current-bandwidth 0", "--current-bandwidth");
  expect_bad_input("--what bode --current-bandwidth -5", "--current-bandwidth");
  expect_bad_input("--what bode --cut ''", "--cut");
  expect_bad_input("--what response --input nowhere", "--input");
  expect_bad_input("--what response --output plant.nowhere", "--output");
  expect_bad_input("--what response --output ''", "--output");
  expect_bad_input("--what bode --input ref", "--input");  // only for response
  expect_bad_input("--what poles --plant real", "--plant");
  expect_bad_input("--what poles --plant sim --sensor-lags", "--sensor-lags");  // the sim's own
  expect_bad_input("--what poles --plant sim --torque-sensor-lag", "--torque-sensor-lag");
  expect_bad_input("--what poles --plant sim --current-bandwidth 100", "--current-bandwidth");
  EXPECT_EQ(run_cli("analyze --controller dob").status, 2);  // --what is required
}

// A loop that is not stable at K_en is a result of ke-boundary, not bad input: dob is marginal
// everywhere (its estimate integrates), ttc_mnc (designed for the free load) unstable for every
// K_e > 0 of the scan and marginal on the free load.
TEST(CliAnalyze, KeBoundaryOfLoopsNotStableAtKenIsAResult) {
  auto r = run_cli("--json analyze --controller dob --what ke-boundary");
  ASSERT_EQ(r.status, 0) << r.out;
  auto v = boost::json::parse(r.out).as_object();
  EXPECT_EQ(v.at("closed_loop_at_nominal").as_string(), "marginal");
  EXPECT_FALSE(v.at("stable_range_found").as_bool());
  EXPECT_TRUE(v.at("upper_ke_ratio").is_null());
  r = run_cli("analyze --controller ttc_mnc --what ke-boundary");
  ASSERT_EQ(r.status, 0) << r.out;
  EXPECT_NE(r.out.find("unstable at K_e = K_en, and not stable at any K_e of the scan"),
            std::string::npos)
      << r.out;
  EXPECT_NE(r.out.find("marginal with a free load"), std::string::npos) << r.out;
  r = run_cli("--json analyze --controller rrc_ltc --what ke-boundary");
  ASSERT_EQ(r.status, 0) << r.out;
  v = boost::json::parse(r.out).as_object();
  EXPECT_EQ(v.at("closed_loop_at_nominal").as_string(), "stable");
  EXPECT_DOUBLE_EQ(v.at("searched_from").to_number<double>(), 1.0);
}

// The text of margins lists every crossover and marks the headline: errc_ltc at K_en has two
// phase crossovers (none at the phase jump of +-j omega_ae = 129.23 rad/s) and one gain
// crossover.
TEST(CliAnalyze, MarginsTextListsEveryCrossover) {
  const auto r = run_cli("analyze --controller errc_ltc --what margins");
  ASSERT_EQ(r.status, 0) << r.out;
  std::istringstream in(r.out);
  std::string line;
  std::vector<std::string> lines;
  while (std::getline(in, line)) lines.push_back(line);
  ASSERT_EQ(lines.size(), 6u) << r.out;
  EXPECT_EQ(lines[1], "  phase crossovers (GM):");
  EXPECT_EQ(lines[2].rfind("    128.", 0), 0u) << lines[2];
  EXPECT_NE(lines[2].find("[headline]"), std::string::npos) << lines[2];
  EXPECT_EQ(lines[3].rfind("    1149.", 0), 0u) << lines[3];
  EXPECT_NE(lines[3].find("[smallest]"), std::string::npos) << lines[3];
  EXPECT_EQ(lines[4], "  gain crossovers (PM):");
  EXPECT_NE(lines[5].find("[headline, smallest]"), std::string::npos) << lines[5];
  EXPECT_EQ(r.out.find("129.23"), std::string::npos) << r.out;
}

// CSV numbers are the shortest text that reads back as the same double, not 6 fixed decimals.
TEST(CliAnalyze, CsvNumbersRoundTrip) {
  const auto r = run_cli("analyze --controller dob --what bode --csv --points 3 --w-min 1e-7");
  ASSERT_EQ(r.status, 0) << r.out;
  std::istringstream in(r.out);
  std::string line;
  std::getline(in, line);
  std::getline(in, line);
  EXPECT_EQ(line.rfind("1,1e-07,", 0), 0u) << line;
  std::getline(in, line);
  EXPECT_EQ(line.rfind("1,0.1,", 0), 0u) << line;
}

TEST(CliAnalyze, DrivabilityJsonHasTheFourFunctionsAndTheIdeal) {
  const auto r = run_cli("--json analyze --controller dob --what drivability --points 50");
  ASSERT_EQ(r.status, 0) << r.out;
  const auto v = boost::json::parse(r.out).as_object();
  // (2.8) on the default profile: |G_bf| = 1/J_ln with J_ln = 0.1552, negative by convention.
  EXPECT_NEAR(v.at("ideal").at("G_bf").at("value").to_number<double>(), -1.0 / 0.1552, 1e-9);
  EXPECT_NEAR(v.at("ideal").at("G_fb").at("value").to_number<double>(), 1.0 / 1.44e-4, 1e-6);
  const auto& f = v.at("results").at(0).at("functions").as_object();
  for (const char* name : {"G_bf", "G_b", "G_f", "G_fb"}) {
    ASSERT_TRUE(f.contains(name)) << name;
    EXPECT_EQ(f.at(name).at("magnitude_dB").as_array().size(), 50u);
  }
}

TEST(CliAnalyze, BodeCsvHasOneRowPerPointAndRatio) {
  const auto r =
      run_cli("analyze --controller dob --what bode --csv --points 7 --ke-ratio 1 --ke-ratio 2");
  ASSERT_EQ(r.status, 0) << r.out;
  std::istringstream in(r.out);
  std::string line;
  std::getline(in, line);
  EXPECT_EQ(line, "ke_ratio,omega_rad_s,magnitude_dB,phase_deg");
  int rows = 0;
  while (std::getline(in, line)) ++rows;
  EXPECT_EQ(rows, 14);
}

TEST(CliAnalyze, MarginsAndPolesPrintJson) {
  auto r = run_cli("--json analyze --controller dob --what margins --ke-ratio 1");
  ASSERT_EQ(r.status, 0) << r.out;
  auto v = boost::json::parse(r.out).as_object();
  EXPECT_EQ(v.at("cut").as_string(), "iq_ref_A");  // dob has no outer loop
  EXPECT_TRUE(v.at("results").at(0).as_object().contains("gain_crossovers"));
  r = run_cli("--json analyze --controller dob --what poles --discrete");
  ASSERT_EQ(r.status, 0) << r.out;
  v = boost::json::parse(r.out).as_object();
  EXPECT_DOUBLE_EQ(v.at("period_s").to_number<double>(), 125e-6);
  EXPECT_EQ(v.at("results").at(0).at("poles").as_array().size(), 5u);  // 4 plant + 1 DOB
  // The DOB's estimate is a pure integrator in closed loop: a pole at 0, marginal.
  EXPECT_EQ(v.at("results").at(0).at("closed_loop").as_string(), "marginal");
}

// Chapter 3's controllers are designed for the free load; --free-load analyses them there.
TEST(CliAnalyze, FreeLoadMarginsOfTtcMnc) {
  const auto r = run_cli("--json analyze --controller ttc_mnc --what margins --free-load");
  ASSERT_EQ(r.status, 0) << r.out;
  const auto v = boost::json::parse(r.out).as_object();
  const auto& res = v.at("results").at(0);
  EXPECT_DOUBLE_EQ(res.at("ke_ratio").to_number<double>(), 0.0);
  EXPECT_EQ(v.at("cut").as_string(), "ctrl.loop_feedback");
  EXPECT_GT(res.at("gain_margin_dB").to_number<double>(), 10.0);
  EXPECT_GT(res.at("phase_margin_deg").to_number<double>(), 45.0);
}

// Table 2.1 through the command line: the negative gain margin at 5.5 K_en comes out negative.
TEST(CliAnalyze, RrcLtcMarginsAndKeBoundary) {
  auto r =
      run_cli("--json analyze --controller rrc_ltc --what margins --ke-ratio 1 --ke-ratio 5.5");
  ASSERT_EQ(r.status, 0) << r.out;
  auto v = boost::json::parse(r.out).as_object();
  EXPECT_EQ(v.at("cut").as_string(), "ctrl.loop_feedback");
  const auto& res = v.at("results").as_array();
  EXPECT_NEAR(res.at(0).at("gain_margin_dB").to_number<double>(), 11.789, 0.3);
  EXPECT_NEAR(res.at(1).at("gain_margin_dB").to_number<double>(), -5.508, 0.3);
  EXPECT_FALSE(res.at(1).at("closed_loop_stable").as_bool());
  r = run_cli("--json analyze --controller rrc_ltc --what ke-boundary");
  ASSERT_EQ(r.status, 0) << r.out;
  v = boost::json::parse(r.out).as_object();
  const double upper = v.at("upper_ke_ratio").to_number<double>();
  EXPECT_GT(upper, 5.0);
  EXPECT_LT(upper, 5.5);
}

TEST(CliAnalyze, ErrcLtcRobustnessHoldsOverTheDefaultSweep) {
  const auto r = run_cli("--json analyze --controller errc_ltc --what robustness --points 300");
  ASSERT_EQ(r.status, 0) << r.out;
  const auto v = boost::json::parse(r.out).as_object();
  const auto& res = v.at("results").as_array();
  EXPECT_EQ(res.size(), 7u);  // 0.5 ... 5.5 K_en
  for (const auto& x : res) EXPECT_TRUE(x.at("holds").as_bool()) << x;
}

// The small-gain verdict and max |T Delta| do not depend on --points (Fig. 2.18: fails for
// rrc_ltc at 5.5 K_en).
TEST(CliAnalyze, RobustnessVerdictIndependentOfPoints) {
  double first = 0.0;
  for (const char* points : {"20", "50", "100", "1000"}) {
    const auto r =
        run_cli(std::string("--json analyze --controller rrc_ltc --what robustness --ke-ratio 5.5 "
                            "--points ") +
                points);
    ASSERT_EQ(r.status, 0) << r.out;
    const auto v = boost::json::parse(r.out);
    const auto& res = v.at("results").at(0);
    EXPECT_FALSE(res.at("holds").as_bool()) << points;
    const double worst = res.at("worst_ratio").to_number<double>();
    if (first == 0.0) first = worst;
    EXPECT_NEAR(worst, first, 1e-6 * first) << points;
  }
}

}  // namespace
