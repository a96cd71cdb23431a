// POST /api/v1/rig/check on jointrigd with the emulated CAN rig (--rig can --emulate): the
// identity reads in a parked-loop window, the current pulse as a run of the daemon's loop, the
// report as API.md "Rig check" shows it; 400 for options out of bounds, 409 on a simulated rig.
// Paced: the CAN rig runs in real time.
#include <gtest/gtest.h>

#include <boost/json.hpp>
#include <string>

#include "daemon/plan/json_schema.hpp"
#include "tests/support/daemon_fixture.hpp"

namespace jointrig {
namespace {

namespace json = boost::json;

class RigCheckDaemonPacedTest : public test::DaemonTest {
 protected:
  RigCheckDaemonPacedTest() : DaemonTest("jointrig-rigcheck") {}
};

TEST_F(RigCheckDaemonPacedTest, PassesOnTheEmulatedCanRigThroughTheLoop) {
  start({"--rig", "can", "--emulate", "--profile", "can_cia402", "--pace", "realtime", "--rt-setup",
         "warn"});
  // On a loaded machine the idle emulated rig can trip rig_lost (the emulator thread starved)
  // before the check: then it is a 409, and the rig is reset (--auth none: admin) and checked
  // again, at most five times.
  json::value r;
  for (int attempt = 0; attempt < 5; ++attempt) {
    (void)call("POST", "/api/v1/reset");
    r = call("POST", "/api/v1/rig/check", "{}");
    if (r.is_object() && r.as_object().contains("passed")) break;
  }
  ASSERT_TRUE(r.is_object() && r.as_object().contains("passed")) << r << "\n" << daemon_->log();
  EXPECT_TRUE(r.at("passed").as_bool()) << r << "\n" << daemon_->log();
  EXPECT_EQ(r.at("profile").as_string(), "can_cia402");
  // The 200 answer as web/openapi.json declares it (the conformance test sees only 400 and 409,
  // on a simulated rig).
  const auto doc = call("GET", "/api/v1/openapi.json", "", 200);
  try {
    JsonSchema(doc, "#/components/schemas/RigCheck").validate(r);
  } catch (const SchemaError& e) {
    ADD_FAILURE() << "the answer does not match RigCheck: " << e.what();
  }
  bool saw_sign = false;
  bool saw_identity = false;
  for (const auto& row : r.at("rows").as_array()) {
    const std::string check(row.at("check").as_string());
    EXPECT_NE(row.at("result").as_string(), "fail") << row;
    if (check == "torque sensor sign") saw_sign = row.at("value").as_double() > 0.0;
    if (check == "identity (0x1018)") saw_identity = row.at("result").as_string() == "pass";
  }
  EXPECT_TRUE(saw_sign) << r;
  EXPECT_TRUE(saw_identity) << r;
  // The loop is idle again and not tripped; a second check with other options runs too.
  json::value again;
  for (int attempt = 0; attempt < 5; ++attempt) {
    (void)call("POST", "/api/v1/reset");
    again = call("POST", "/api/v1/rig/check", R"({"pulse_fraction": 0.02, "pulse_s": 0.03})");
    if (again.is_object() && again.as_object().contains("passed")) break;
  }
  ASSERT_TRUE(again.is_object() && again.as_object().contains("passed")) << again;
  EXPECT_TRUE(again.at("passed").as_bool()) << again;
  EXPECT_NEAR(again.at("pulse").at("fraction").as_double(), 0.02, 1e-9);
  // The pulse ended as every run does: ramped to zero, the loop idle again (not running).
  const auto rig = call("GET", "/api/v1/rig", "", 200);
  EXPECT_NE(rig.at("loop").at("state").as_string(), "running") << rig;
}

TEST_F(RigCheckDaemonPacedTest, RefusesBadOptionsNamingTheField) {
  start({"--rig", "can", "--emulate", "--profile", "can_cia402", "--pace", "realtime", "--rt-setup",
         "warn"});
  auto field = [&](const std::string& body) {
    const auto r = call("POST", "/api/v1/rig/check", body, 400);
    return r.is_object() ? std::string(r.at("error").at("field").as_string()) : "";
  };
  EXPECT_EQ(field(R"({"pulse_fraction": 0.5})"), "pulse_fraction");
  EXPECT_EQ(field(R"({"pulse_s": 2})"), "pulse_s");
  EXPECT_EQ(field(R"({"pulse_s": "long"})"), "pulse_s");
  EXPECT_EQ(field(R"({"amplitude": 1})"), "amplitude");
}

TEST_F(RigCheckDaemonPacedTest, IsAConflictOnTheSimulatedRig) {
  start({});
  const auto r = call("POST", "/api/v1/rig/check", "{}", 409);
  ASSERT_TRUE(r.is_object()) << r;
  EXPECT_NE(std::string(r.at("error").at("message").as_string()).find("CAN"), std::string::npos)
      << r;
}

}  // namespace
}  // namespace jointrig
