#include <gtest/gtest.h>

#include <boost/json.hpp>
#include <cmath>
#include <string>
#include <vector>

#include "tests/daemon/cli/run_cli.hpp"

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

// The "error" object of a JSON error report; fails the test if `out` is not one.
boost::json::object error_of(const std::string& out) {
  boost::system::error_code ec;
  const auto v = boost::json::parse(out, ec);
  if (ec || !v.is_object() || !v.as_object().contains("error")) {
    ADD_FAILURE() << "not a JSON error: " << out;
    return {};
  }
  return v.at("error").as_object();
}

std::string field_of(const boost::json::object& error) {
  const auto* f = error.if_contains("field");
  return f != nullptr && f->is_string() ? std::string(f->as_string()) : "<no field>";
}

// For every controller: the plant's frequencies at the design's K_en, computed here from the
// default profile's K_sn and J_ln, and a unit for every gain and frequency.
TEST(CliDesign, EveryControllerPrintsThePlantFrequenciesAndEveryUnit) {
  const Result list = run_cli("--json design --controller bogus");
  ASSERT_EQ(list.status, 2);
  const std::string known = std::string(error_of(list.out).at("message").as_string());
  const std::vector<std::string> controllers = {
      "none",    "dob",      "ltc_dob",       "rrc_ltc",           "ttc_mnc",
      "ttc_pid", "errc_ltc", "force_impulse", "force_impulse_ltc", "velocity_pi"};
  for (const auto& c : controllers) {
    EXPECT_NE(known.find(c), std::string::npos) << c << " is not a controller: " << known;
    const Result r = run_cli("--json design --controller " + c);
    ASSERT_EQ(r.status, 0) << c;
    const auto v = boost::json::parse(r.out).as_object();
    const auto& f = v.at("frequencies").as_object();
    const auto& units = v.at("units").as_object();
    const double ken = v.at("Ken_Nm_rad").to_number<double>();
    const double ks = 1.258e4, jl = 0.1552;  // rigs/profiles/default.toml
    EXPECT_NEAR(f.at("omega_a_rad_s").to_number<double>(), std::sqrt(ks / jl), 1e-6) << c;
    EXPECT_GT(f.at("omega_r_rad_s").to_number<double>(), f.at("omega_a_rad_s").to_number<double>());
    EXPECT_NEAR(f.at("omega_ae_rad_s").to_number<double>(), std::sqrt(ken / jl), 1e-6) << c;
    EXPECT_NEAR(f.at("omega_re_rad_s").to_number<double>(), std::sqrt((ken + ks) / jl), 1e-6) << c;
    EXPECT_FALSE(f.contains("omega_ar_rad_s")) << c;
    for (const auto* group : {&v.at("gains").as_object(), &f}) {
      for (const auto& [k, x] : *group) {
        ASSERT_TRUE(units.contains(k)) << c << ": no unit for " << k;
        EXPECT_FALSE(units.at(k).as_string().empty()) << c << " " << k;
      }
    }
    EXPECT_EQ(units.size(), v.at("gains").as_object().size() + f.size()) << c;
  }
}

// The units of the TTC and RRC gains (Tables 3.2 and 2.2).
TEST(CliDesign, GainUnitsAreStated) {
  const auto ttc = boost::json::parse(run_cli("--json design --controller ttc_mnc").out);
  EXPECT_EQ(ttc.at("units").at("K_pt").as_string(), "A/(N m)");
  EXPECT_EQ(ttc.at("units").at("K_i1").as_string(), "A/(N m s)");
  EXPECT_EQ(ttc.at("units").at("f_s").as_string(), "A s/rad");
  const auto rrc = boost::json::parse(run_cli("--json design --controller rrc_ltc").out);
  EXPECT_EQ(rrc.at("units").at("K_vf").as_string(), "A s/rad");
  EXPECT_EQ(rrc.at("units").at("alpha").as_string(), "-");
  EXPECT_NE(std::string(rrc.at("notes").at("H_r").as_string()).find("(2.48)"), std::string::npos);
  // The text form states them too.
  const Result text = run_cli("design --controller ttc_mnc");
  EXPECT_NE(text.out.find("K_pt = "), std::string::npos) << text.out;
  EXPECT_NE(text.out.find(" [A/(N m)]"), std::string::npos) << text.out;
}

TEST(CliDesign, BadPolesExitTwoNamingPoles) {
  // Wrong count or value: the design rejects them, naming controller.poles_rad_s.
  for (const char* poles : {"350,350", "350,-350,350", "350,0,350", "350,nan,350"}) {
    const Result r = run_cli(std::string("--json design --controller ttc_mnc --poles ") + poles);
    EXPECT_EQ(r.status, 2) << poles;
    EXPECT_EQ(field_of(error_of(r.out)), "controller.poles_rad_s") << r.out;
  }
  // Malformed lists never reach the design: an empty entry is not dropped, text is no number.
  for (const char* poles : {"300,,400", "350,350,350,", ",350,350,350", "abc", "350,35O,350"}) {
    const Result r = run_cli(std::string("--json design --controller ttc_mnc --poles ") + poles);
    EXPECT_EQ(r.status, 2) << poles;
    const auto e = error_of(r.out);
    EXPECT_EQ(field_of(e), "--poles") << r.out;
    EXPECT_EQ(e.at("code").as_string(), "bad_input");
  }
}

// A poles list is an error for every controller that places no poles, naming the field.
TEST(CliDesign, PolesForAControllerThatPlacesNoneExitTwo) {
  for (const char* c : {"none", "dob", "ltc_dob", "rrc_ltc", "errc_ltc", "force_impulse",
                        "force_impulse_ltc", "velocity_pi"}) {
    const Result r = run_cli(std::string("--json design --controller ") + c + " --poles 1,2,3");
    EXPECT_EQ(r.status, 2) << c;
    const auto e = error_of(r.out);
    EXPECT_EQ(field_of(e), "controller.poles_rad_s") << r.out;
    EXPECT_EQ(std::string(e.at("message").as_string()),
              std::string("controller.poles_rad_s: ") + c + " places no poles");
    EXPECT_EQ(run_cli(std::string("--json design --controller ") + c).status, 0) << c;
  }
}

// --ken: 0 is not "not given", and --option Ken_Nm_rad is not a silent second source.
TEST(CliDesign, BadOrConflictingKenExitsTwoNamingKen) {
  for (const char* ken : {"0", "-5", "nan", "inf", "abc", "1e999"}) {
    const Result r = run_cli(std::string("--json design --controller errc_ltc --ken=") + ken);
    EXPECT_EQ(r.status, 2) << ken;
    EXPECT_EQ(field_of(error_of(r.out)), "--ken") << r.out;
  }
  const Result both =
      run_cli("--json design --controller errc_ltc --ken 2592 --option Ken_Nm_rad=1000");
  EXPECT_EQ(both.status, 2);
  EXPECT_EQ(field_of(error_of(both.out)), "--ken") << both.out;
  const Result twice =
      run_cli("--json design --controller dob --option g_dm_rad_s=500 --option g_dm_rad_s=600");
  EXPECT_EQ(twice.status, 2);
  EXPECT_EQ(field_of(error_of(twice.out)), "--option") << twice.out;
  // Each source alone is used: K_en = 1000 gives beta = 4 K_en / K_s (4.7).
  for (const char* src : {"--ken 1000", "--option Ken_Nm_rad=1000"}) {
    const Result r = run_cli(std::string("--json design --controller errc_ltc ") + src);
    ASSERT_EQ(r.status, 0) << src;
    EXPECT_NEAR(boost::json::parse(r.out).at("gains").at("beta").to_number<double>(),
                4.0 * 1000.0 / 1.258e4, 1e-9)
        << src;
  }
}

TEST(CliDesign, UnknownControllerExitsTwoNamingTheField) {
  const Result r = run_cli("--json design --controller bogus");
  EXPECT_EQ(r.status, 2);
  EXPECT_EQ(field_of(error_of(r.out)), "controller.type") << r.out;
}

TEST(CliDesign, BadOptionExitsTwoNamingTheOption) {
  Result r = run_cli("--json design --controller dob --option g_dm_rad_s=-3");
  EXPECT_EQ(r.status, 2);
  EXPECT_NE(r.out.find("g_dm_rad_s"), std::string::npos) << r.out;
  EXPECT_EQ(field_of(error_of(r.out)), "controller.options.g_dm_rad_s") << r.out;
  r = run_cli("--json design --controller dob --option wrong=3");
  EXPECT_EQ(r.status, 2);
  EXPECT_EQ(field_of(error_of(r.out)), "controller.options.wrong") << r.out;
  r = run_cli("--json design --controller dob --option g_dm_rad_s=abc");
  EXPECT_EQ(r.status, 2);
  EXPECT_EQ(field_of(error_of(r.out)), "--option") << r.out;
}

TEST(CliDesign, InvalidProfileExitsTwo) {
  const Result r = run_cli("--json design --controller dob --profile /nonexistent.toml");
  EXPECT_EQ(r.status, 2);
  const auto e = error_of(r.out);
  EXPECT_NE(std::string(e.at("message").as_string()).find("nonexistent"), std::string::npos);
  EXPECT_EQ(field_of(e), "--profile");
}

TEST(CliDesign, MissingRequiredOptionExitsTwo) {
  EXPECT_EQ(run_cli("design").status, 2);
  // Under --json a command-line error is a JSON error too.
  const Result r = run_cli("--json design");
  EXPECT_EQ(r.status, 2);
  EXPECT_NE(std::string(error_of(r.out).at("message").as_string()).find("--controller"),
            std::string::npos)
      << r.out;
}

}  // namespace
