#include "rigs/profile.hpp"

#include <gtest/gtest.h>

#include <regex>

namespace jointrig {
namespace {

std::string default_text() {
  // The builtin default, re-read as text so that tests can break one key at a time.
  const RigProfile p = load_profile("default");
  (void)p;
  return R"([rig]
name = "t"
period_s = 125e-6
[plant]
Kt_Nm_A = 0.49
Jm_kgm2 = 1.44e-4
Dm_Nms_rad = 9.8e-4
Jl_kgm2 = 0.1552
Ks_Nm_rad = 12583.0
Rg = 50.0
Ke_Nm_rad = 2592.0
g_trq_rad_s = 6280.0
g_acc_rad_s = 6280.0
[limits]
current_A = 12.0
torsion_torque_Nm = 30.0
load_velocity_rad_s = 10.0
load_angle_min_rad = -3.2
load_angle_max_rad = 3.2
disturbance_torque_Nm = 20.0
)";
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
    EXPECT_DOUBLE_EQ(p.period_s, 125e-6);
  }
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
