#include "daemon/acceptance/recipe.hpp"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <string>

#include "rt_core/core/field_error.hpp"
#include "tests/daemon/acceptance/fake_tests.hpp"

namespace jointrig::acceptance {
namespace {

using testing::FakeRegistry;
using testing::FakeTest;
using testing::returns;

class RecipeTest : public ::testing::Test {
 protected:
  RecipeTest() {
    reg.add(FakeTest("zero", {{"offset_Nm", "N m", "sensor offset"}, {"noise_Nm", "N m", ""}},
                     returns({}), true));
    reg.add(FakeTest("kt", {{"kt_Nm_A", "N m/A", "torque constant"}}, returns({})));
  }

  static constexpr const char* kGood = R"(
version = 3
variant = "default"
controller = "ttc_mnc"

[tests.zero]
duration_s = 0.5
[tests.zero.offset_Nm]
unit = "N m"
low = -0.05
high = 0.05
[tests.zero.noise_Nm]
unit = "N m"
high = 0.02

[tests.kt]
current_A = [1.0, 2.0]
[tests.kt.kt_Nm_A]
unit = "N m/A"
low = 0.46
high = 0.52
marginal = 0.005
)";

  // The field parse_recipe() names for `text`, or "" when it accepts it.
  [[nodiscard]] std::string refused(const std::string& text) const {
    try {
      (void)parse_recipe(text, "r.toml", "r", reg.lookup());
    } catch (const FieldError& e) {
      EXPECT_NE(std::string(e.what()).find(e.field()), std::string::npos)
          << e.field() << " | " << e.what();
      return e.field();
    }
    return "";
  }

  static std::string replace(std::string s, const std::string& from, const std::string& to) {
    const auto p = s.find(from);
    EXPECT_NE(p, std::string::npos) << from;
    return s.replace(p, from.size(), to);
  }

  FakeRegistry reg;
};

TEST_F(RecipeTest, ReadsTestsInFileOrderWithSettingsLimitsAndHash) {
  // "zero" sorts after "kt": the file's order must win.
  const Recipe r = parse_recipe(kGood, "r.toml", "fallback", reg.lookup());
  EXPECT_EQ(r.name, "fallback");
  EXPECT_EQ(r.version, "3");
  EXPECT_EQ(r.variant, "default");
  EXPECT_EQ(r.controller, "ttc_mnc");
  ASSERT_EQ(r.tests.size(), 2U);
  EXPECT_EQ(r.tests[0].name, "zero");
  EXPECT_EQ(r.tests[1].name, "kt");
  EXPECT_DOUBLE_EQ(r.tests[0].settings.at("duration_s").as_double(), 0.5);
  EXPECT_EQ(r.tests[1].settings.at("current_A").as_array().size(), 2U);
  ASSERT_EQ(r.tests[0].measures.size(), 2U);
  EXPECT_EQ(r.tests[0].measures[0].name, "offset_Nm");
  EXPECT_FALSE(r.tests[0].measures[1].limits.min.has_value());
  EXPECT_DOUBLE_EQ(*r.tests[0].measures[1].limits.max, 0.02);
  EXPECT_DOUBLE_EQ(r.tests[1].measures[0].limits.marginal, 0.005);
  // SHA-256 of the bytes: one changed byte (a comment) changes it.
  EXPECT_EQ(r.sha256, sha256_hex(kGood));
  EXPECT_EQ(r.sha256.size(), 64U);
  const Recipe r2 = parse_recipe(std::string(kGood) + "# x\n", "r.toml", "f", reg.lookup());
  EXPECT_NE(r2.sha256, r.sha256);
}

TEST_F(RecipeTest, Sha256MatchesTheStandardVector) {
  EXPECT_EQ(sha256_hex("abc"), "ba7816bf8f01cfea414140de5dae2223b00361a396177a9cb410ff61f20015ad");
}

TEST_F(RecipeTest, RefusesEachBadFieldByName) {
  EXPECT_EQ(refused(kGood), "");
  EXPECT_EQ(
      refused(replace(replace(kGood, "[tests.kt]", "[tests.kz]"), "[tests.kt.", "[tests.kz.")),
      "tests.kz");
  EXPECT_EQ(refused(replace(kGood, "[tests.kt.kt_Nm_A]", "[tests.kt.kt_Nm_B]")),
            "tests.kt.kt_Nm_B");
  EXPECT_EQ(refused(replace(kGood, "unit = \"N m/A\"", "unit = \"N m\"")), "tests.kt.kt_Nm_A.unit");
  EXPECT_EQ(refused(replace(kGood, "unit = \"N m/A\"\n", "")), "tests.kt.kt_Nm_A.unit");
  EXPECT_EQ(refused(replace(kGood, "low = 0.46", "low = 0.6")), "tests.kt.kt_Nm_A.low");
  EXPECT_EQ(refused(replace(kGood, "low = 0.46", "low = \"x\"")), "tests.kt.kt_Nm_A.low");
  EXPECT_EQ(refused(replace(kGood, "high = 0.52", "high = nan")), "tests.kt.kt_Nm_A.high");
  EXPECT_EQ(refused(replace(kGood, "marginal = 0.005", "marginal = -1.0")),
            "tests.kt.kt_Nm_A.marginal");
  EXPECT_EQ(refused(replace(kGood, "marginal = 0.005", "marginal = 0.05")),
            "tests.kt.kt_Nm_A.marginal");
  EXPECT_EQ(refused(replace(kGood, "marginal = 0.005", "margin = 0.005")),
            "tests.kt.kt_Nm_A.margin");
  EXPECT_EQ(refused(replace(kGood, "low = 0.46\nhigh = 0.52", "")), "tests.kt.kt_Nm_A");
  // A measurement without limits is refused: every measurement is judged.
  EXPECT_EQ(refused(replace(kGood, "[tests.zero.noise_Nm]\nunit = \"N m\"\nhigh = 0.02\n", "")),
            "tests.zero.noise_Nm");
  EXPECT_EQ(refused(replace(kGood, "version = 3\n", "")), "version");
  EXPECT_EQ(refused(replace(kGood, "version = 3", "version = 3.5")), "version");
  EXPECT_EQ(refused(replace(kGood, "variant = \"default\"\n", "")), "variant");
  EXPECT_EQ(refused(replace(kGood, "controller = \"ttc_mnc\"", "controller = \"ttc_xx\"")),
            "controller");
  EXPECT_EQ(refused(replace(kGood, "version = 3", "version = 3\ncolour = 1")), "colour");
  EXPECT_EQ(refused(replace(kGood, "duration_s = 0.5", "duration_s = 1979-05-27")),
            "tests.zero.duration_s");
  EXPECT_EQ(refused("version = 1\nvariant = \"v\"\ncontroller = \"none\"\n"), "tests");
  EXPECT_EQ(refused("version = 1\nvariant = \"v\"\ncontroller = \"none\"\ntests = 3\n"), "tests");
  EXPECT_EQ(refused("version = [\n"), "--recipe");
}

TEST_F(RecipeTest, LowAboveHighNamesLowAndSaysBoth) {
  try {
    (void)parse_recipe(replace(kGood, "low = 0.46", "low = 0.6"), "r.toml", "r", reg.lookup());
    FAIL() << "accepted low > high";
  } catch (const FieldError& e) {
    EXPECT_EQ(std::string(e.what()), "tests.kt.kt_Nm_A.low: 0.6 is above high = 0.52");
  }
}

TEST_F(RecipeTest, WrittenTomlReadsBackToTheSameRecipe) {
  const Recipe r = parse_recipe(replace(kGood, "version = 3", "name = \"n\"\nversion = \"3\""),
                                "r.toml", "f", reg.lookup());
  const std::string text = recipe_toml(r);
  const Recipe back = parse_recipe(text, "back.toml", "other", reg.lookup());
  EXPECT_EQ(back.name, "n");
  EXPECT_EQ(back.version, "3");
  ASSERT_EQ(back.tests.size(), 2U);
  EXPECT_EQ(back.tests[0].name, "zero") << text;
  EXPECT_EQ(back.tests[0].settings, r.tests[0].settings);
  EXPECT_EQ(back.tests[1].settings, r.tests[1].settings);
  for (std::size_t i = 0; i < 2; ++i) {
    for (std::size_t j = 0; j < r.tests[i].measures.size(); ++j) {
      const auto& a = r.tests[i].measures[j];
      const auto& b = back.tests[i].measures[j];
      EXPECT_EQ(a.unit, b.unit);
      EXPECT_EQ(a.limits.min, b.limits.min);
      EXPECT_EQ(a.limits.max, b.limits.max);
      EXPECT_EQ(a.limits.marginal, b.limits.marginal);
    }
  }
}

TEST_F(RecipeTest, LoadNamesTheFileAndUsesItsStem) {
  const auto dir = std::filesystem::temp_directory_path() / "jointrig_recipe_test";
  std::filesystem::create_directories(dir);
  const auto file = dir / "variant_a.toml";
  std::ofstream(file) << kGood;
  const Recipe r = load_recipe(file, reg.lookup());
  EXPECT_EQ(r.name, "variant_a");
  EXPECT_EQ(r.source, file.string());
  try {
    (void)load_recipe(dir / "missing.toml", reg.lookup());
    FAIL() << "read a missing file";
  } catch (const FieldError& e) {
    EXPECT_EQ(e.field(), "--recipe");
  }
  std::filesystem::remove_all(dir);
}

}  // namespace
}  // namespace jointrig::acceptance
