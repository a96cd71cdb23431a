#include "rigs/can/can_config.hpp"

#include <gtest/gtest.h>

#include <cstdlib>
#include <fstream>
#include <regex>
#include <sstream>
#include <string>

#include "rigs/profile/profile.hpp"

namespace jointrig {
namespace {

std::string builtin_text(const std::string& name) {
  // Round-trips through load_profile's source: re-read the file from the source tree.
  const char* dir = std::getenv("JOINTRIG_SOURCE_DIR");
  std::string path = std::string(dir != nullptr ? dir : ".") + "/rigs/profiles/" + name + ".toml";
  std::ifstream in(path);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

std::string replace(std::string text, const std::string& from, const std::string& to) {
  const auto at = text.find(from);
  EXPECT_NE(at, std::string::npos) << from;
  if (at != std::string::npos) text.replace(at, from.size(), to);
  return text;
}

TEST(CanProfile, BothExampleProfilesLoadAndFitTheBus) {
  for (const std::string name : {"can_cia402", "can_odrive"}) {
    const RigProfile p = load_profile(name);
    ASSERT_TRUE(p.has_can) << name;
    EXPECT_DOUBLE_EQ(p.period_s, 1e-3);
    const BusBudget b = bus_budget(p.can, p.period_s);
    EXPECT_LE(b.load, kMaxBusLoad) << name << "\n" << b.describe();
    EXPECT_GT(b.load, 0.5) << name;
  }
  EXPECT_FALSE(load_profile("default").has_can);
}

TEST(CanProfile, WorstCaseFrameBits) {
  // Davis et al. 2007, eq. (1): 8 data bytes, 11-bit id: 135 bits; 0 bytes: 55 bits.
  EXPECT_EQ(classic_frame_bits(8), 135u);
  EXPECT_EQ(classic_frame_bits(0), 55u);
  EXPECT_EQ(classic_frame_bits(4), 95u);
  const FdBits fd = fd_frame_bits(8);
  EXPECT_EQ(fd.nominal, 34u);
  EXPECT_GT(fd.data, 69u);
}

TEST(CanProfile, RefusesEightKilohertzOnClassicOneMegabit) {
  const std::string text =
      replace(builtin_text("can_cia402"), "period_s = 1e-3", "period_s = 125e-6");
  try {
    (void)parse_profile(
        replace(text, "feedback_deadline_s = 0.0005", "feedback_deadline_s = 0.00005"), "t.toml");
    FAIL() << "8 kHz on classic CAN at 1 Mbit/s was accepted";
  } catch (const ProfileError& e) {
    EXPECT_EQ(e.field(), "rig.period_s");
    const std::string m = e.what();
    EXPECT_NE(m.find("1000 kbit/s"), std::string::npos) << m;
    EXPECT_NE(m.find("SYNC"), std::string::npos) << m;
    EXPECT_NE(m.find("joint TPDO1"), std::string::npos) << m;
    EXPECT_NE(m.find("135 bits"), std::string::npos) << m;
    // 686 bits per period at 1 Mbit/s over 125 us: 548 % of the bus.
    EXPECT_TRUE(std::regex_search(m, std::regex("of 125.00 us = 54[0-9]\\.[0-9] % bus load"))) << m;
    EXPECT_NE(m.find("70 % limit"), std::string::npos) << m;
  }
}

TEST(CanProfile, FdAtFiveMegabitCarriesEightKilohertz) {
  std::string text = replace(builtin_text("can_cia402"), "period_s = 1e-3", "period_s = 125e-6");
  text = replace(text, "feedback_deadline_s = 0.0005", "feedback_deadline_s = 0.00005");
  text = replace(text, "fd = false", "fd = true\ndata_bitrate = 8000000");
  // FD at 1/8 Mbit/s: the arbitration phase dominates; the bus still cannot carry 8 kHz.
  EXPECT_THROW((void)parse_profile(text, "t.toml"), ProfileError);
  const RigProfile p = load_profile("can_cia402");
  CanConfig c = p.can;
  c.fd = true;
  c.data_bitrate = 8'000'000;
  EXPECT_GT(bus_budget(c, 125e-6).load, kMaxBusLoad) << bus_budget(c, 125e-6).describe();
  EXPECT_LT(bus_budget(c, 500e-6).load, kMaxBusLoad) << bus_budget(c, 500e-6).describe();
}

struct BadKey {
  const char* from;
  const char* to;
  const char* field;
};

TEST(CanProfile, EveryBadKeyIsNamed) {
  const BadKey cases[] = {
      {"interface = \"can0\"", "interface = 3", "can.interface"},
      {"bitrate = 1000000", "bitrate = 2000000", "can.bitrate"},
      {"bitrate = 1000000", "bitrate = 1000000\ndata_bitrate = 2000000", "can.data_bitrate"},
      {"codec = \"cia402\"\nnode_id = 1", "codec = \"canopen\"\nnode_id = 1", "can.joint.codec"},
      {"node_id = 1\n", "node_id = 128\n", "can.joint.node_id"},
      {"node_id = 2\n", "node_id = 1\n", "can.disturbance.node_id"},
      {"rated_torque_Nm = 0.2", "rated_torque_Nm = -0.2", "can.joint.rated_torque_Nm"},
      {"sign = 1\nvelocity_feedback = true", "sign = 0\nvelocity_feedback = true",
       "can.joint.sign"},
      {"velocity_feedback = true", "velocity_feedback = false", "can.joint.velocity_feedback"},
      {"heartbeat_timeout_s = 0.05  # 0x1016", "heartbeat_timeout_s = 0.03  # 0x1016",
       "can.joint.heartbeat_timeout_s"},
      {"type = \"i16\"", "type = \"i12\"", "can.torque_sensor.type"},
      {"byte = 0\n", "byte = 1\n", "can.torque_sensor.byte"},
      {"byte_order = \"little\"", "byte_order = \"middle\"", "can.torque_sensor.byte_order"},
      {"mode = \"cyclic\"", "mode = \"polled\"", "can.torque_sensor.mode"},
      {"id = 0x190", "id = 0x181", "can.torque_sensor.id"},
      {"scale = 0.001 ", "scale = 0.0 ", "can.torque_sensor.scale"},
      {"feedback_deadline_s = 0.0005", "feedback_deadline_s = 0.002", "can.feedback_deadline_s"},
      {"[can.joint]", "[can.joint]\nbogus = 1", "can.joint.bogus"},
  };
  const std::string good = builtin_text("can_cia402");
  for (const auto& c : cases) {
    const std::string text = replace(good, c.from, c.to);
    try {
      (void)parse_profile(text, "t.toml");
      ADD_FAILURE() << c.field << ": accepted";
    } catch (const ProfileError& e) {
      EXPECT_NE(std::string(e.what()).find(c.field), std::string::npos)
          << c.field << ": " << e.what();
    }
  }
}

}  // namespace
}  // namespace jointrig
