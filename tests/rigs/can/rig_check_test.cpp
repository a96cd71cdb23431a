// The bring-up check (rigs/can/rig_check.hpp) against the device emulators over the socket pair:
// it passes on each example profile, and a flipped encoder or torque sensor fails the row that
// names that channel, and only the rows that depend on it.
#include "rigs/can/rig_check.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <memory>
#include <string>

#include "rigs/can/can_emulator.hpp"
#include "rigs/can/can_rig.hpp"
#include "rigs/can/cia402.hpp"
#include "rigs/profile/profile.hpp"
#include "rt_core/core/field_error.hpp"

namespace jointrig {
namespace {

using Result = RigCheckRow::Result;

struct Checked {
  RigCheckReport report;
  std::uint64_t hb_timeouts = 0;
  std::string joint_state, dist_state;
  const RigCheckRow* row(const std::string& check) const {
    for (const auto& r : report.rows) {
      if (r.check == check) return &r;
    }
    return nullptr;
  }
  std::vector<std::string> failed() const {
    std::vector<std::string> out;
    for (const auto& r : report.rows) {
      if (r.result == Result::fail) out.push_back(r.check);
    }
    return out;
  }
};

/// The check on the emulated rig of `profile_name`, with `fault` set on the emulator first.
Checked check(const std::string& profile_name, std::atomic<bool> CanFaults::*fault = nullptr) {
  const RigProfile profile = load_profile(profile_name);
  auto made = make_emulated_can_rig(profile);
  auto& rig = static_cast<CanRig&>(*made);
  rig.configure();
  if (fault != nullptr) (rig.emulator()->faults().*fault).store(true);
  Checked c;
  c.report = run_rig_check(rig, profile, RigCheckOptions{});
  c.hb_timeouts = rig.emulator()->heartbeat_timeouts();
  c.joint_state = cia402::to_string(rig.joint_state());
  c.dist_state = cia402::to_string(rig.disturbance_state());
  return c;
}

std::string dump(const Checked& c) {
  return c.report.table() + "emulator heartbeat timeouts: " + std::to_string(c.hb_timeouts) +
         ", drives " + c.joint_state + " / " + c.dist_state + "\n";
}

class RigCheckBoth : public ::testing::TestWithParam<const char*> {};

TEST_P(RigCheckBoth, PassesOnTheEmulatedRig) {
  const Checked c = check(GetParam());
  EXPECT_TRUE(c.report.passed()) << dump(c);
  for (const char* name :
       {"current sign", "motor encoder sign", "motor velocity sign", "load encoder sign",
        "load velocity sign", "torque sensor sign", "encoder scales", "heartbeat period"}) {
    const RigCheckRow* r = c.row(name);
    ASSERT_NE(r, nullptr) << name << "\n" << dump(c);
    EXPECT_EQ(r->result, Result::pass) << name << "\n" << dump(c);
  }
  // The measured values are the physics of the pulse, not placeholders.
  EXPECT_NEAR(c.row("current sign")->value, c.report.pulse_iq_A, 0.2 * c.report.pulse_iq_A);
  EXPECT_NEAR(c.row("encoder scales")->value, 1.0, 0.1) << dump(c);
  EXPECT_NEAR(c.row("heartbeat period")->value, 100.0, 10.0) << dump(c);
  EXPECT_LE(c.report.pulse_torque_Nm, 0.10 * c.report.peak_torque_Nm);
  // The basis is the joint's peak torque for every codec, not a CiA 402 drive's rated torque
  // (which only sets its resolution): 5 % of limits.current_A.
  const RigProfile p = load_profile(GetParam());
  EXPECT_DOUBLE_EQ(c.report.peak_torque_Nm, p.can.joint.torque_constant_Nm_A * p.limits.current_A);
  EXPECT_NEAR(c.report.pulse_iq_A, 0.05 * p.limits.current_A, 1e-12);
}

TEST_P(RigCheckBoth, FlippedJointEncoderFailsNamingThetaM) {
  const Checked c = check(GetParam(), &CanFaults::flip_joint_encoder);
  EXPECT_FALSE(c.report.passed()) << dump(c);
  const auto failed = c.failed();
  EXPECT_EQ(failed, (std::vector<std::string>{"motor encoder sign", "motor velocity sign"}))
      << dump(c);
  const RigCheckRow* r = c.row("motor encoder sign");
  ASSERT_NE(r, nullptr);
  EXPECT_NE(r->channel.find("theta_m_rad"), std::string::npos) << r->channel;
  EXPECT_NE(r->channel.find("joint drive"), std::string::npos) << r->channel;
  EXPECT_LT(r->value, 0.0);
  EXPECT_NE(r->detail.find("wrong sign"), std::string::npos) << r->detail;
}

TEST_P(RigCheckBoth, FlippedLoadEncoderFailsNamingThetaL) {
  const Checked c = check(GetParam(), &CanFaults::flip_load_encoder);
  EXPECT_FALSE(c.report.passed()) << dump(c);
  EXPECT_EQ(c.failed(), (std::vector<std::string>{"load encoder sign", "load velocity sign"}))
      << dump(c);
  const RigCheckRow* r = c.row("load encoder sign");
  ASSERT_NE(r, nullptr);
  EXPECT_NE(r->channel.find("theta_l_rad"), std::string::npos) << r->channel;
  EXPECT_NE(r->channel.find("disturbance drive"), std::string::npos) << r->channel;
  EXPECT_NE(r->detail.find("can.disturbance.sign"), std::string::npos) << r->detail;
}

TEST_P(RigCheckBoth, FlippedTorqueSensorFailsNamingTauS) {
  const Checked c = check(GetParam(), &CanFaults::flip_torque_sensor);
  EXPECT_FALSE(c.report.passed()) << dump(c);
  EXPECT_EQ(c.failed(), (std::vector<std::string>{"torque sensor sign"})) << dump(c);
  const RigCheckRow* r = c.row("torque sensor sign");
  ASSERT_NE(r, nullptr);
  EXPECT_NE(r->channel.find("tau_s_Nm"), std::string::npos) << r->channel;
  EXPECT_LT(r->value, 0.0);
  EXPECT_NE(r->detail.find("can.torque_sensor.sign"), std::string::npos) << r->detail;
}

INSTANTIATE_TEST_SUITE_P(Profiles, RigCheckBoth, ::testing::Values("can_cia402", "can_odrive"));

TEST(RigCheck, ReadsCia402IdentityNameAndVersion) {
  const Checked c = check("can_cia402");
  const RigCheckRow* id = c.row("identity (0x1018)");
  ASSERT_NE(id, nullptr) << dump(c);
  EXPECT_EQ(id->result, Result::pass);
  // The emulator's numbers (rigs/can/can_emulator.cpp): vendor 0x4A520000, serial 1000 + node.
  EXPECT_NE(id->detail.find("vendor 0x4A520000"), std::string::npos) << id->detail;
  EXPECT_NE(id->detail.find("serial 0x000003E9"), std::string::npos) << id->detail;
  const RigCheckRow* name = c.row("device name (0x1008)");
  ASSERT_NE(name, nullptr);
  EXPECT_EQ(name->result, Result::pass);
  EXPECT_EQ(name->detail, "\"jointrig emulated CiA 402 drive\"");  // 31 bytes: 5 segments
  const RigCheckRow* sw = c.row("software version (0x100A)");
  ASSERT_NE(sw, nullptr);
  EXPECT_EQ(sw->detail, "\"emu-402 1.0.0\"");
}

TEST(RigCheck, ReadsOdriveVersion) {
  const Checked c = check("can_odrive");
  const RigCheckRow* v = c.row("firmware (Get_Version)");
  ASSERT_NE(v, nullptr) << dump(c);
  EXPECT_EQ(v->result, Result::pass);
  EXPECT_NE(v->detail.find("firmware 0.6.10"), std::string::npos) << v->detail;
}

TEST(RigCheck, RefusesAPulseBeyondItsBound) {
  const RigProfile profile = load_profile("can_cia402");
  auto made = make_emulated_can_rig(profile);
  auto& rig = static_cast<CanRig&>(*made);
  auto field_of = [&](RigCheckOptions o) -> std::string {
    try {
      RigCheck c(rig, profile, o);
    } catch (const FieldError& e) {
      return e.field();
    }
    return "accepted";
  };
  EXPECT_EQ(field_of({0.2, 0.04}), "pulse_fraction");
  EXPECT_EQ(field_of({0.0, 0.04}), "pulse_fraction");
  EXPECT_EQ(field_of({0.05, 0.5}), "pulse_s");
  EXPECT_EQ(field_of({0.05, 0.005}), "pulse_s");  // fewer than 10 periods
  EXPECT_EQ(field_of({0.10, 0.1}), "accepted");
}

// CiA 301 7.2.4.3.6-7, segmented upload: the bytes of each frame.
TEST(Cia402Codec, SegmentedSdoUploadBytes) {
  const CanFrame init = cia402::sdo_upload_segmented(3, 0x1008, 0, 31);
  EXPECT_EQ(init.can_id(), 0x583u);
  const std::uint8_t want_init[8] = {0x41, 0x08, 0x10, 0x00, 31, 0, 0, 0};
  EXPECT_TRUE(std::equal(want_init, want_init + 8, init.data.begin()));
  const auto r = cia402::decode_sdo_reply(init, 3);
  ASSERT_TRUE(r);
  EXPECT_EQ(r->kind, cia402::SdoReply::Kind::upload_segmented);
  EXPECT_EQ(r->value, 31u);

  const CanFrame q0 = cia402::sdo_upload_segment_request(3, false);
  const CanFrame q1 = cia402::sdo_upload_segment_request(3, true);
  EXPECT_EQ(q0.can_id(), 0x603u);
  EXPECT_EQ(q0.data[0], 0x60);
  EXPECT_EQ(q1.data[0], 0x70);
  EXPECT_EQ(cia402::decode_sdo_segment_request(q1, 3), std::optional<bool>(true));
  EXPECT_FALSE(cia402::decode_sdo_segment_request(q1, 4));

  const std::uint8_t text[7] = {'a', 'b', 'c', 'd', 'e', 'f', 'g'};
  const CanFrame full = cia402::sdo_upload_segment(3, true, text, 7, false);
  EXPECT_EQ(full.data[0], 0x10);  // t = 1, n = 0, c = 0
  const CanFrame last = cia402::sdo_upload_segment(3, false, text, 3, true);
  EXPECT_EQ(last.data[0], 0x09);  // t = 0, n = 4 (bits 3-1), c = 1
  const auto s = cia402::decode_sdo_segment(last, 3);
  ASSERT_TRUE(s);
  EXPECT_TRUE(s->last);
  EXPECT_FALSE(s->toggle);
  EXPECT_EQ(s->length, 3);
  EXPECT_EQ(s->data[2], 'c');
  // An expedited reply is not a segment, and a segment is not an SDO reply with an index.
  EXPECT_FALSE(cia402::decode_sdo_segment(cia402::sdo_upload_reply(3, 0x1018, 1, 4, 4), 3));
  EXPECT_FALSE(cia402::decode_sdo_reply(last, 3));
}

}  // namespace
}  // namespace jointrig
