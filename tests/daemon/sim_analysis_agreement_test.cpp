// The simulated rig and the analysis agree (issue 11): for rrc_ltc and errc_ltc over K_e / K_en
// from 0.014 to 394.8 (the ends of Fig. 4.20, and 5.0 / 5.5 of Fig. 2.20), the ideal rig's
// stable-or-unstable verdict of a step into a bilateral K_e (`jointrig run`, one ke_sweep point
// per run so that no trip is latched into the next) equals the discrete analysis' closed-loop
// poles (`jointrig analyze --what poles --discrete`) on the same plant: the ideal rig is the
// nominal plant without D_s and D_e, which is what the analysis models. The realistic rig (the
// default profile's [sim]: D_s, D_e, J_l + J_d, its current loop and sensor lags, friction and
// noise) agrees with the analysis of the simulated plant (`--plant sim`), and, at 5.5 K_en, not
// with the nominal analysis: its damping keeps the loop of Fig. 2.20 stable. At 394.8 K_en the
// rig agrees once its sensor noise is off (see the test there).

#include <gtest/gtest.h>

#include <boost/json.hpp>
#include <filesystem>
#include <fstream>
#include <string>

#include "tests/daemon/cli/run_cli.hpp"

namespace jointrig {
namespace {

namespace json = boost::json;
using test::run_cli;

constexpr double kKen = 2592.0;  // the default profile's K_en [N m/rad]

bool analysis_stable(const std::string& controller, double ratio,
                     const std::string& plant = "nominal") {
  const auto r = run_cli("analyze --controller " + controller + " --plant " + plant +
                         " --what poles --discrete --json --ke-ratio " + std::to_string(ratio));
  EXPECT_EQ(r.status, 0) << r.out;
  return json::parse(r.out).at("results").at(0).at("stable").as_bool();
}

// The run's verdict: stable when it neither tripped nor grew.
// `quiet`: the realistic rig without its sensor noise.
bool rig_stable(const std::string& controller, double ratio, std::string& detail, bool ideal = true,
                bool quiet = false) {
  json::object rig = {{"ideal", ideal},
                      {"environment", {{"mode", "bilateral"}, {"theta_c_rad", 0.0}}}};
  if (quiet) {
    rig["sensors"] = {{"torque_noise_Nm", 0.0},
                      {"accelerometer_noise_rad_s2", 0.0},
                      {"current_noise_A", 0.0},
                      {"disturbance_torque_noise_Nm", 0.0}};
  }
  const json::value plan = {
      {"type", "ke_sweep"},
      {"controller", {{"type", controller}}},
      {"rig", rig},
      {"duration_s", 1.5},
      {"reference", {{"type", "step"}, {"amplitude", 1.0}, {"start_s", 0.1}}},
      {"points", json::array{{{"Ke_Nm_rad", ratio * kKen}, {"Ken_Nm_rad", kKen}}}},
      {"recording", {{"decimation", 64}}}};
  const auto file = std::filesystem::path(testing::TempDir()) /
                    ("jointrig_agree_" + controller + "_" + std::to_string(ratio) +
                     (ideal ? "" : "_real") + (quiet ? "_quiet" : "") + ".json");
  std::ofstream(file) << json::serialize(plan);
  const auto r = run_cli("run --json " + file.string());
  EXPECT_TRUE(r.status == 0 || r.status == 1) << r.out;
  const auto doc = json::parse(r.out);
  const auto& point = doc.at("metrics").at("points").at(0);
  detail =
      json::serialize(point.at("end")) + ", growth " + json::serialize(point.at("growth_rate_1_s"));
  EXPECT_EQ(doc.at("failed").as_bool(), r.status == 1);
  return r.status == 0;
}

class SimAgreesWithAnalysis : public ::testing::TestWithParam<std::tuple<std::string, double>> {};

TEST_P(SimAgreesWithAnalysis, TheIdealRigsVerdictIsTheAnalysis) {
  const auto& [controller, ratio] = GetParam();
  std::string detail;
  const bool rig = rig_stable(controller, ratio, detail);
  const bool analysis = analysis_stable(controller, ratio);
  EXPECT_EQ(rig, analysis) << controller << " at K_e = " << ratio << " K_en: rig "
                           << (rig ? "stable" : "unstable") << " (" << detail << "), analysis "
                           << (analysis ? "stable" : "unstable");
}

INSTANTIATE_TEST_SUITE_P(RrcAndErrc, SimAgreesWithAnalysis,
                         ::testing::Combine(::testing::Values("rrc_ltc", "errc_ltc"),
                                            ::testing::Values(0.014, 1.0, 5.0, 5.5, 39.48, 394.8)));

class RealisticSimAgreesWithSimAnalysis
    : public ::testing::TestWithParam<std::tuple<std::string, double>> {};

TEST_P(RealisticSimAgreesWithSimAnalysis, TheRealisticRigsVerdictIsTheAnalysisOfTheSimPlant) {
  const auto& [controller, ratio] = GetParam();
  std::string detail;
  const bool rig = rig_stable(controller, ratio, detail, false);
  const bool analysis = analysis_stable(controller, ratio, "sim");
  EXPECT_EQ(rig, analysis) << controller << " at K_e = " << ratio << " K_en: realistic rig "
                           << (rig ? "stable" : "unstable") << " (" << detail
                           << "), analysis of the sim plant " << (analysis ? "stable" : "unstable");
}

INSTANTIATE_TEST_SUITE_P(RrcAndErrc, RealisticSimAgreesWithSimAnalysis,
                         ::testing::Combine(::testing::Values("rrc_ltc", "errc_ltc"),
                                            ::testing::Values(0.014, 1.0, 5.0, 5.5, 39.48)));

// At the stiff end (394.8 K_en, K_e = 1.0e6 N m/rad) the analysis of the sim plant gives
// rrc_ltc a lightly damped mode, max |z| = 0.99974 (decaying at 2.1 1/s). The realistic rig's
// sensor noise keeps exciting it, and in 1.5 s its envelope grows from the noise floor (the run
// measured +0.83 1/s): the growth rate reads noise build-up as instability. Without the noise,
// the rig agrees with the analysis (measured -18 1/s). errc_ltc agrees with the noise on.
TEST(RealisticSimAgreesWithSimAnalysis, AtTheStiffEndTheRigAgreesOnceItsNoiseIsOff) {
  std::string detail;
  EXPECT_TRUE(analysis_stable("rrc_ltc", 394.8, "sim"));
  EXPECT_TRUE(rig_stable("rrc_ltc", 394.8, detail, false, true)) << detail;
  EXPECT_TRUE(analysis_stable("errc_ltc", 394.8, "sim"));
  EXPECT_TRUE(rig_stable("errc_ltc", 394.8, detail, false)) << detail;
}

// What --plant sim changes: the realistic rig's damping keeps rrc_ltc stable at 5.5 K_en, which
// the nominal analysis (no D_s, no D_e) calls unstable.
TEST(RealisticSimAgreesWithSimAnalysis, TheSimPlantsDampingIsWhatKeepsFig220sLoopStable) {
  std::string detail;
  EXPECT_TRUE(rig_stable("rrc_ltc", 5.5, detail, false)) << detail;
  EXPECT_TRUE(analysis_stable("rrc_ltc", 5.5, "sim"));
  EXPECT_FALSE(analysis_stable("rrc_ltc", 5.5, "nominal"));
}

// Fig. 2.20 itself, on the analysis' side: 5.0 K_en stable, 5.5 K_en not (|z| = 1.0005).
TEST(SimAgreesWithAnalysis, TheAnalysisGivesFig220) {
  EXPECT_TRUE(analysis_stable("rrc_ltc", 5.0));
  EXPECT_FALSE(analysis_stable("rrc_ltc", 5.5));
}

}  // namespace
}  // namespace jointrig
