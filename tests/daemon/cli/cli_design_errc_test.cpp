// `jointrig design` for the chapter 4-5 controllers: Tables 4.3 and 5.1 from the command line.

#include <gtest/gtest.h>
#include <sys/wait.h>

#include <array>
#include <boost/json.hpp>
#include <cmath>
#include <cstdio>
#include <string>

namespace {

boost::json::object design_json(const std::string& args, int& status) {
  const std::string cmd = std::string(JOINTRIG_CLI_PATH) + " " + args + " 2>/dev/null";
  FILE* p = popen(cmd.c_str(), "r");
  std::string out;
  std::array<char, 4096> buf{};
  while (std::fgets(buf.data(), buf.size(), p) != nullptr) out += buf.data();
  status = WEXITSTATUS(pclose(p));
  return status == 0 ? boost::json::parse(out).as_object() : boost::json::object{};
}

double at(const boost::json::object& o, const char* group, const char* key) {
  return o.at(group).at(key).to_number<double>();
}

TEST(CliDesignErrc, ErrcLtcReproducesTable4_3) {
  int status = -1;
  const auto v = design_json("design --controller errc_ltc --ken 2592 --json", status);
  ASSERT_EQ(status, 0);
  EXPECT_EQ(v.at("controller").as_string(), "errc_ltc");
  EXPECT_EQ(v.at("reference").as_string(), "tau_l^cmd [N m]");
  EXPECT_NEAR(at(v, "gains", "beta"), 0.824, 0.01 * 0.824);
  EXPECT_NEAR(at(v, "gains", "Kp"), 2.493, 0.01 * 2.493);
  EXPECT_NEAR(at(v, "gains", "Ki"), 80.54, 0.01 * 80.54);
  EXPECT_NEAR(at(v, "frequencies", "omega_ae_rad_s"), 129.23, 0.01 * 129.23);
  EXPECT_NEAR(at(v, "frequencies", "omega_re_errc_rad_s"), 288.97, 0.01 * 288.97);
  EXPECT_NEAR(at(v, "frequencies", "omega_re_rad_s"), 312.62, 0.01 * 312.62);
  EXPECT_FALSE(v.at("frequencies").as_object().contains("omega_re_plant_rad_s"));  // one name
  EXPECT_FALSE(v.at("frequencies").as_object().contains("omega_ar_rad_s"));
  EXPECT_DOUBLE_EQ(v.at("Ken_Nm_rad").to_number<double>(), 2592.0);
  EXPECT_NE(std::string(v.at("notes").at("H_r").as_string()).find("(4.12)"), std::string::npos);
  EXPECT_NEAR(at(v, "frequencies", "H_r"), std::sqrt(5.0), 1e-9);
}

TEST(CliDesignErrc, KenChangesTheDesign) {
  int status = -1;
  const auto v = design_json("design --controller errc_ltc --ken 1579 --json", status);
  ASSERT_EQ(status, 0);
  EXPECT_NEAR(at(v, "gains", "beta"), 4.0 * 1579.0 / 1.258e4, 1e-9);
  EXPECT_NEAR(at(v, "frequencies", "omega_ae_rad_s"), std::sqrt(1579.0 / 0.1552), 1e-9);
}

TEST(CliDesignErrc, ForceImpulseReproducesTable5_1) {
  int status = -1;
  const auto v = design_json("design --controller force_impulse --ken 2592 --json", status);
  ASSERT_EQ(status, 0);
  EXPECT_NEAR(at(v, "gains", "beta"), 0.824, 0.01 * 0.824);
  EXPECT_NEAR(at(v, "gains", "Kv"), 2.493, 0.01 * 2.493);
  EXPECT_NEAR(at(v, "gains", "Kp"), 80.54, 0.01 * 80.54);
  EXPECT_NEAR(at(v, "frequencies", "omega_ae_rad_s"), 129.23, 0.01 * 129.23);
  EXPECT_NEAR(at(v, "frequencies", "omega_re_rad_s"), 312.62, 0.01 * 312.62);  // omega_re^Plant
  EXPECT_NEAR(at(v, "frequencies", "omega_re_errc_rad_s"), 288.97, 0.01 * 288.97);
  EXPECT_NEAR(at(v, "frequencies", "H_r"), std::sqrt(5.0), 1e-9);  // (5.9)
  // Table 5.1's units: K_v [(rad/s)/(N m)], K_p [(rad/s)/(N m s)] (5.6)-(5.7).
  EXPECT_EQ(v.at("units").at("Kv").as_string(), "(rad/s)/(N m)");
  EXPECT_EQ(v.at("units").at("Kp").as_string(), "(rad/s)/(N m s)");
}

TEST(CliDesignErrc, BadGammaExitsTwo) {
  int status = -1;
  (void)design_json("design --controller errc_ltc --option gamma2=0.1 --json", status);
  EXPECT_EQ(status, 2);
}

}  // namespace
