#include "rigs/profile/profile.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <regex>

#include "tests/support/profile_text.hpp"

namespace jointrig {
namespace {

std::string default_text() {
  return test::minimal_profile_toml();
}

void expect_error(const std::string& text, const std::string& needle) {
  try {
    (void)parse_profile(text, "test.toml");
    FAIL() << "expected an error containing " << needle;
  } catch (const ProfileError& e) {
    EXPECT_NE(std::string(e.what()).find(needle), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("test.toml"), std::string::npos) << e.what();
  }
}

TEST(Profile, BuiltinProfilesLoadAndValidate) {
  for (const auto& name : builtin_profiles()) {
    const RigProfile p = load_profile(name);
    EXPECT_EQ(p.name, name);
    EXPECT_NO_THROW(p.plant.validate());
    // The seed's 8 kHz without delay, except on the rigs of a CAN rig's timing (the CAN profiles,
    // whose bus carries 1 kHz, and their simulated twin sim_1khz): 1 kHz with one period of delay.
    const bool can_timing = p.has_can || name == "sim_1khz";
    EXPECT_DOUBLE_EQ(p.period_s, can_timing ? 1e-3 : 125e-6) << name;
    EXPECT_EQ(p.delay_periods, can_timing ? 1 : 0) << name;
  }
  EXPECT_DOUBLE_EQ(load_profile("default").period_s, 125e-6);
  EXPECT_DOUBLE_EQ(load_profile("printed").period_s, 125e-6);
  EXPECT_EQ(load_profile("default").delay_periods, 0);
  EXPECT_DOUBLE_EQ(load_profile("sim_1khz").period_s, 1e-3);
  EXPECT_EQ(load_profile("sim_1khz").delay_periods, 1);
  EXPECT_DOUBLE_EQ(load_profile("printed").plant.Jl_kgm2, 0.16);
}

TEST(Profile, ParsesEveryKey) {
  const RigProfile p = parse_profile(default_text(), "test.toml");
  EXPECT_DOUBLE_EQ(p.plant.Ks_Nm_rad, 12583.0);
  EXPECT_DOUBLE_EQ(p.limits.load_angle_min_rad, -3.2);
}

TEST(Profile, MissingKeyIsNamed) {
  expect_error(std::regex_replace(default_text(), std::regex("Rg = 50.0\n"), ""),
               "plant.Rg: missing");
}

TEST(Profile, NegativeValueIsNamed) {
  expect_error(std::regex_replace(default_text(), std::regex("Jl_kgm2 = 0.1552"), "Jl_kgm2 = -1"),
               "plant.Jl_kgm2: must be positive");
}

TEST(Profile, NonFiniteValueIsNamed) {
  expect_error(
      std::regex_replace(default_text(), std::regex("Ks_Nm_rad = 12583.0"), "Ks_Nm_rad = nan"),
      "plant.Ks_Nm_rad: must be finite");
  expect_error(
      std::regex_replace(default_text(), std::regex("current_A = 12.0"), "current_A = inf"),
      "limits.current_A: must be finite");
}

TEST(Profile, UnknownKeyIsNamed) {
  expect_error(default_text() + "bogus_key = 1\n", "limits.bogus_key: unknown key");
}

// A misspelt table is named as unknown (with the file), not reported as the first key it hides.
TEST(Profile, MisspeltTableIsNamedAsUnknown) {
  expect_error(std::regex_replace(default_text(), std::regex("\\[limits\\]"), "[limitz]"),
               "test.toml: limitz: unknown table (known tables: rig, plant, limits, sim, timing, "
               "design, can)");
  expect_error("stray = 1\n" + default_text(), "test.toml: stray: unknown key");
}

// Numbers in errors are shown as they read back: 1e-07, not std::to_string's -0.000000.
TEST(Profile, TinyNumbersInErrorsAreNotRoundedAway) {
  expect_error(
      std::regex_replace(default_text(), std::regex("Jl_kgm2 = 0.1552"), "Jl_kgm2 = -1e-7"),
      "plant.Jl_kgm2: must be positive (got -1e-07)");
  expect_error(
      std::regex_replace(default_text(), std::regex("Dm_Nms_rad = 9.8e-4"), "Dm_Nms_rad = -2.5e-9"),
      "plant.Dm_Nms_rad: must not be negative (got -2.5e-09)");
}

TEST(Profile, WrongTypeAndSyntaxErrorsAreNamed) {
  expect_error(std::regex_replace(default_text(), std::regex("Rg = 50.0"), "Rg = \"fifty\""),
               "plant.Rg: must be a number");
  expect_error("[rig\nname=1", "test.toml:");
}

TEST(Profile, UnknownNameOrMissingFileIsAnError) {
  EXPECT_THROW((void)load_profile("/nonexistent/profile.toml"), ProfileError);
}

}  // namespace
}  // namespace jointrig

namespace jointrig {
namespace {

const char* kSimTable = R"(
[sim]
seed = 7
substeps = 8
[sim.plant]
coulomb_Nm = 0.02
[sim.environment]
mode = "bilateral"
theta_c_rad = -0.1
[sim.sensors]
encoder_counts = 4096
torque_noise_Nm = 0.05
)";

TEST(ProfileSim, BuiltinProfilesCarryARealisticSimTable) {
  for (const auto& name : builtin_profiles()) {
    const RigProfile p = load_profile(name);
    ASSERT_TRUE(p.has_sim) << name;
    EXPECT_FALSE(p.sim.ideal);
    EXPECT_GT(p.sim.coulomb_Nm, 0.0);
    EXPECT_GT(p.sim.sensors.torque_noise_Nm, 0.0);
    EXPECT_GT(p.sim.sensors.encoder_counts, 0);
    EXPECT_EQ(p.sim.environment.mode, EnvironmentMode::unilateral);
    // The nominal load inertia is that of the load with the disturbance actuator's rotor.
    EXPECT_NEAR(p.sim.load_inertia_kgm2(), p.plant.Jl_kgm2, 1e-12) << name;
    EXPECT_DOUBLE_EQ(p.sim.plant.Ks_Nm_rad, p.plant.Ks_Nm_rad);
  }
}

TEST(ProfileSim, WithoutSimTableTheRigIsTheIdealNominalOne) {
  const RigProfile p = parse_profile(default_text(), "test.toml");
  EXPECT_FALSE(p.has_sim);
  EXPECT_TRUE(p.sim.ideal);
  EXPECT_DOUBLE_EQ(p.sim.plant.Jl_kgm2, p.plant.Jl_kgm2);
  EXPECT_DOUBLE_EQ(p.sim.environment.Ke_Nm_rad, p.plant.Ke_Nm_rad);
}

TEST(ProfileSim, ReadsKeysAndKeepsDefaultsForTheRest) {
  const RigProfile p = parse_profile(default_text() + kSimTable, "test.toml");
  ASSERT_TRUE(p.has_sim);
  EXPECT_FALSE(p.sim.ideal);
  EXPECT_EQ(p.sim.seed, 7u);
  EXPECT_EQ(p.sim.substeps, 8);
  EXPECT_DOUBLE_EQ(p.sim.coulomb_Nm, 0.02);
  EXPECT_EQ(p.sim.environment.mode, EnvironmentMode::bilateral);
  EXPECT_DOUBLE_EQ(p.sim.environment.theta_c_rad, -0.1);
  EXPECT_EQ(p.sim.sensors.encoder_counts, 4096);
  EXPECT_DOUBLE_EQ(p.sim.sensors.torque_noise_Nm, 0.05);
  EXPECT_DOUBLE_EQ(p.sim.plant.Jm_kgm2, p.plant.Jm_kgm2);  // not given: the nominal value
  EXPECT_DOUBLE_EQ(p.sim.sensors.accelerometer_noise_rad_s2, 0.0);
}

TEST(ProfileSim, BadKeysAndValuesAreNamed) {
  const std::string base = default_text() + kSimTable;
  expect_error(base + "bogus = 1\n", "sim.sensors.bogus: unknown key");
  expect_error(
      std::regex_replace(base, std::regex("torque_noise_Nm = 0.05"), "torque_noise_Nm = -0.05"),
      "sim.sensors.torque_noise_Nm: must not be negative");
  expect_error(std::regex_replace(base, std::regex("\"bilateral\""), "\"sticky\""),
               "sim.environment.mode: unknown environment mode 'sticky'");
  expect_error(std::regex_replace(base, std::regex("substeps = 8"), "substeps = 2.5"),
               "sim.substeps: must be an integer");
  expect_error(std::regex_replace(base, std::regex("substeps = 8"), "substeps = 0"),
               "sim.substeps: must be in 1");
  expect_error(std::regex_replace(base, std::regex("seed = 7"), "seed = \"x\""),
               "sim.seed: must be a number");
}

TEST(ProfileSim, EveryListedFieldIsSettable) {
  for (const auto& f : sim_fields()) {
    SimConfig c = SimConfig::nominal(load_profile("default").plant);
    switch (f.kind) {
      case SimField::Kind::boolean:
        EXPECT_NO_THROW(set_sim_bool(c, f.key, true, "sim.")) << f.key;
        break;
      case SimField::Kind::name:
        EXPECT_NO_THROW(
            set_sim_string(c, f.key, f.key == "integrator" ? "rk4" : "unilateral", "sim."))
            << f.key;
        break;
      default:
        EXPECT_NO_THROW(set_sim_number(c, f.key, 3.0, "sim.")) << f.key;
        EXPECT_THROW(set_sim_number(c, f.key, std::nan(""), "sim."), std::invalid_argument);
    }
  }
  SimConfig c;
  EXPECT_THROW(set_sim_number(c, "nope", 1.0, "rig."), std::invalid_argument);
}

}  // namespace
}  // namespace jointrig
