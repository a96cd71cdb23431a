// jointrig rig check on the emulated CAN rig (in-process emulators over the socket pair): exit 0
// with every check passed, exit 1 naming the channel of a flipped sign, exit 2 for bad input.
#include <gtest/gtest.h>

#include <boost/json.hpp>
#include <string>

#include "tests/daemon/cli/run_cli.hpp"

namespace jointrig {
namespace {

using test::run_cli;
namespace json = boost::json;

const json::object* row(const json::value& report, const std::string& check) {
  for (const auto& r : report.at("rows").as_array()) {
    if (r.at("check").as_string() == check) return &r.as_object();
  }
  return nullptr;
}

TEST(CliRigCheck, PassesOnEachEmulatedProfile) {
  for (const char* profile : {"can_cia402", "can_odrive"}) {
    const auto r = run_cli(std::string("rig check --profile ") + profile + " --emulate --json");
    ASSERT_EQ(r.status, 0) << profile << "\n" << r.out;
    const json::value v = json::parse(r.out);
    EXPECT_TRUE(v.at("passed").as_bool()) << r.out;
    EXPECT_EQ(v.at("profile").as_string(), profile);
    const auto* m = row(v, "motor encoder sign");
    ASSERT_NE(m, nullptr) << r.out;
    EXPECT_EQ(m->at("result").as_string(), "pass");
    EXPECT_GT(m->at("value").as_double(), 0.0);
    EXPECT_LE(v.at("pulse").at("fraction").as_double(), 0.10 + 1e-12);
  }
}

TEST(CliRigCheck, FlippedEncoderFailsNamingTheChannel) {
  const auto r =
      run_cli("rig check --profile can_cia402 --emulate --emulate-fault flip_joint_encoder");
  EXPECT_EQ(r.status, 1) << r.out;
  // The table: the failed row names the channel, and the verdict counts it.
  EXPECT_NE(r.out.find("motor encoder sign"), std::string::npos) << r.out;
  const std::size_t at = r.out.find("\nmotor encoder sign ");
  ASSERT_NE(at, std::string::npos) << r.out;
  const std::string line = r.out.substr(at + 1, r.out.find('\n', at + 1) - at - 1);
  EXPECT_NE(line.find("theta_m_rad, joint drive (CiA 402, node 1)"), std::string::npos) << line;
  EXPECT_NE(line.find(" fail "), std::string::npos) << line;
  EXPECT_NE(r.out.find("FAIL (2 of"), std::string::npos) << r.out;

  const auto s =
      run_cli("rig check --profile can_odrive --emulate --emulate-fault flip_torque_sensor --json");
  EXPECT_EQ(s.status, 1) << s.out;
  const json::value v = json::parse(s.out);
  EXPECT_FALSE(v.at("passed").as_bool());
  const auto* t = row(v, "torque sensor sign");
  ASSERT_NE(t, nullptr);
  EXPECT_EQ(t->at("result").as_string(), "fail");
  EXPECT_NE(std::string(t->at("channel").as_string()).find("tau_s_Nm"), std::string::npos);
}

TEST(CliRigCheck, BadInputIsExitTwoNamingTheOption) {
  auto field = [](const std::string& args) {
    const auto r = run_cli("rig check " + args + " --json");
    EXPECT_EQ(r.status, 2) << args << "\n" << r.out;
    const json::value v = json::parse(r.out);
    return std::string(v.at("error").at("field").as_string());
  };
  EXPECT_EQ(field("--profile can_cia402 --emulate --pulse-fraction 0.5"), "--pulse-fraction");
  EXPECT_EQ(field("--profile can_cia402 --emulate --pulse-s 1"), "--pulse-s");
  EXPECT_EQ(field("--profile default --emulate"), "--profile");  // no [can] section
  EXPECT_EQ(field("--profile can_cia402 --emulate-fault flip_joint_encoder"), "--emulate-fault");
  EXPECT_EQ(field("--profile can_cia402 --emulate --emulate-fault nope"), "--emulate-fault");
}

}  // namespace
}  // namespace jointrig
