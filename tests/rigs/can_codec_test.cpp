// Exact bytes of the CAN codecs against published examples (each vector cites its source).
#include <gtest/gtest.h>

#include <vector>

#include "rigs/can/can_sensor.hpp"
#include "rigs/can/cia402.hpp"
#include "rigs/can/odrive_can.hpp"

namespace jointrig {
namespace {

std::vector<int> bytes(const CanFrame& f) {
  return {f.data.begin(), f.data.begin() + f.len};
}

// NMT: identifier 0x000, two bytes (command specifier, node id); Start Remote Node = 1
// (Festo "CiA 402 for motor controller" manual GDCP-CMMS/D-C-CO-EN, section 3.6.2; Burkert
// 8645 user guide p. 145 shows reset node "81 00" at identifier 0).
TEST(Cia402Codec, NmtStartAndResetBytes) {
  const CanFrame start = cia402::nmt(cia402::NmtCommand::start, 3);
  EXPECT_EQ(start.can_id(), 0x000u);
  EXPECT_EQ(bytes(start), (std::vector<int>{0x01, 0x03}));
  EXPECT_EQ(bytes(cia402::nmt(cia402::NmtCommand::reset_node, 0)), (std::vector<int>{0x81, 0x00}));
}

// SYNC: identifier 0x080 with no data (CiA 301 predefined connection set; CANopenNode
// CANopenEditor minimal_project.xdd, "SYNC message is transmitted with data length 0").
TEST(Cia402Codec, SyncIsAnEmptyFrameAt0x080) {
  const CanFrame s = cia402::sync();
  EXPECT_EQ(s.can_id(), 0x080u);
  EXPECT_EQ(s.len, 0);
}

// Expedited SDO download: command byte 0x2F (1 byte), 0x2B (2), 0x23 (4); then index LSB first,
// sub-index, data LSB first; the server confirms with 0x60 at 0x580 + node (MTS Temposonics
// E-Series CANopen operation manual, 5.6.1, Tables 8 and 9; Curtis 3401T manual, "Expedited
// SDOs": 2Fh/2Bh/23h, confirm 60h, abort 80h).
TEST(Cia402Codec, SdoExpeditedDownloadBytes) {
  const CanFrame mode = cia402::sdo_download(1, {0x6060, 0, 10, 1});
  EXPECT_EQ(mode.can_id(), 0x601u);
  EXPECT_EQ(bytes(mode), (std::vector<int>{0x2F, 0x60, 0x60, 0x00, 0x0A, 0x00, 0x00, 0x00}));
  const CanFrame hb = cia402::sdo_download(2, {0x1017, 0, 100, 2});
  EXPECT_EQ(bytes(hb), (std::vector<int>{0x2B, 0x17, 0x10, 0x00, 0x64, 0x00, 0x00, 0x00}));
  const CanFrame consumer = cia402::sdo_download(2, {0x1016, 1, 0x007F0032, 4});
  EXPECT_EQ(bytes(consumer), (std::vector<int>{0x23, 0x16, 0x10, 0x01, 0x32, 0x00, 0x7F, 0x00}));

  CanFrame ok = CanFrame::classic(0x581, 8);
  const int reply[8] = {0x60, 0x60, 0x60, 0x00, 0, 0, 0, 0};
  for (int i = 0; i < 8; ++i)
    ok.data[static_cast<std::size_t>(i)] = static_cast<std::uint8_t>(reply[i]);
  const auto r = cia402::decode_sdo_reply(ok, 1);
  ASSERT_TRUE(r);
  EXPECT_EQ(r->kind, cia402::SdoReply::Kind::download_ok);
  EXPECT_EQ(r->index, 0x6060);
  EXPECT_FALSE(cia402::decode_sdo_reply(ok, 2)) << "another node's reply";

  const auto abort = cia402::decode_sdo_reply(cia402::sdo_abort(1, 0x6060, 0, 0x06090030), 1);
  ASSERT_TRUE(abort);
  EXPECT_EQ(abort->kind, cia402::SdoReply::Kind::abort);
  EXPECT_EQ(abort->value, 0x06090030u);
  // The server side reads back what the client wrote.
  const auto q = cia402::decode_sdo_request(consumer, 2);
  ASSERT_TRUE(q);
  EXPECT_TRUE(q->download);
  EXPECT_EQ(q->value, 0x007F0032u);
  EXPECT_EQ(q->size, 4);
}

// The controlword commands and statusword patterns of CiA 402 (IEC 61800-7-201): shutdown 0x06,
// switch on 0x07, enable operation 0x0F, quick stop 0x02, fault reset 0x80; statusword
// x01x 0111 = operation enabled, x0xx 1000 = fault.
TEST(Cia402Codec, StateMachineWalksToOperationEnabledAndBack) {
  using D = cia402::DriveState;
  EXPECT_EQ(cia402::drive_state(0x0237), D::operation_enabled);
  EXPECT_EQ(cia402::drive_state(0x0250), D::switch_on_disabled);
  EXPECT_EQ(cia402::drive_state(0x0231), D::ready_to_switch_on);
  EXPECT_EQ(cia402::drive_state(0x0233), D::switched_on);
  EXPECT_EQ(cia402::drive_state(0x0218), D::fault);
  EXPECT_EQ(cia402::drive_state(0x0217), D::quick_stop_active);

  D s = D::fault;
  std::uint16_t prev = 0;
  std::vector<std::uint16_t> sent;
  for (int i = 0; i < 8 && s != D::operation_enabled; ++i) {
    const std::uint16_t cw = cia402::controlword_toward(s, true, prev);
    sent.push_back(cw);
    s = cia402::next_state(s, cw, prev);
    prev = cw;
  }
  EXPECT_EQ(s, D::operation_enabled);
  EXPECT_EQ(sent, (std::vector<std::uint16_t>{0x0080, 0x0006, 0x0007, 0x000F}));
  // Quick stop from operation enabled, then disable voltage.
  EXPECT_EQ(cia402::next_state(D::operation_enabled, cia402::kCwQuickStop, 0x0F),
            D::quick_stop_active);
  EXPECT_EQ(cia402::next_state(D::quick_stop_active, 0x0000, 0x02), D::switch_on_disabled);
  // A held fault reset bit is no rising edge.
  EXPECT_EQ(cia402::next_state(D::fault, 0x0080, 0x0080), D::fault);
  EXPECT_EQ(cia402::controlword_toward(D::operation_enabled, false, 0x0F), cia402::kCwShutdown);
}

TEST(Cia402Codec, PdoBytesAreLittleEndian) {
  // RPDO1 of node 1: controlword 0x000F, target torque -250 per mille (0xFF06).
  const CanFrame r = cia402::rpdo1(1, 0x000F, -250);
  EXPECT_EQ(r.can_id(), 0x201u);
  EXPECT_EQ(bytes(r), (std::vector<int>{0x0F, 0x00, 0x06, 0xFF}));
  const CanFrame t = cia402::tpdo1(2, {0x0237, -2, 1000});
  EXPECT_EQ(t.can_id(), 0x182u);
  EXPECT_EQ(bytes(t), (std::vector<int>{0x37, 0x02, 0xFE, 0xFF, 0xFF, 0xFF, 0xE8, 0x03}));
  const auto back = cia402::decode_tpdo1(t, 2);
  ASSERT_TRUE(back);
  EXPECT_EQ(back->position_counts, -2);
  EXPECT_EQ(back->torque_permille, 1000);
  EXPECT_FALSE(cia402::decode_tpdo1(t, 1));
  EXPECT_EQ(bytes(cia402::heartbeat(0x7F, cia402::NmtState::operational)),
            (std::vector<int>{0x05}));
  EXPECT_EQ(cia402::heartbeat(0x7F, cia402::NmtState::operational).can_id(), 0x77Fu);
}

// ODrive CANSimple: "an Axis ID of 0x01 with a command of 0x0C would result in a message ID 0x2C"
// (docs.odriverobotics.com/v/latest/can-protocol.html, "CAN Frame").
TEST(OdriveCodec, IdentifierIsNodeShiftedFiveOrCommand) {
  EXPECT_EQ(odrive::frame_id(0x01, static_cast<odrive::Cmd>(0x0C)), 0x2Cu);
  EXPECT_EQ(odrive::set_input_torque(3, 0.0F).can_id(), (3u << 5) | 0x0E);
}

// odrive-can-protocol 0.1.3, examples/encode_decode.rs (docs.rs): node 1 Set_Input_Vel with
// velocity -2.5 and torque_ff 0.25 is id 0x02D, data 00 00 20 c0 00 00 80 3e; so 0.25 f32 LE is
// 00 00 80 3e, which Set_Input_Torque carries alone.
TEST(OdriveCodec, SetInputTorqueBytes) {
  const CanFrame f = odrive::set_input_torque(1, 0.25F);
  EXPECT_EQ(f.can_id(), 0x02Eu);
  EXPECT_EQ(bytes(f), (std::vector<int>{0x00, 0x00, 0x80, 0x3E}));
  const CanFrame e = odrive::encoder_estimates(1, {-2.5F, 0.25F});
  EXPECT_EQ(bytes(e), (std::vector<int>{0x00, 0x00, 0x20, 0xC0, 0x00, 0x00, 0x80, 0x3E}));
  const auto back = odrive::decode_encoder_estimates(e, 1);
  ASSERT_TRUE(back);
  EXPECT_FLOAT_EQ(back->pos_turns, -2.5F);
  EXPECT_FLOAT_EQ(back->vel_turns_s, 0.25F);
}

// Heartbeat: Axis_Error u32 at byte 0, Axis_State u8 at byte 4. The odrive_can DBC example
// (roxautomation odrive-can docs, "can_interface") encodes Axis_Error 1, Axis_State 11 (HOMING)
// as 01 00 00 00 0b 00 00 00.
TEST(OdriveCodec, HeartbeatDecodes) {
  CanFrame f = CanFrame::classic(odrive::frame_id(0, odrive::Cmd::heartbeat), 8);
  const int b[8] = {0x01, 0x00, 0x00, 0x00, 0x0B, 0x00, 0x00, 0x00};
  for (int i = 0; i < 8; ++i) f.data[static_cast<std::size_t>(i)] = static_cast<std::uint8_t>(b[i]);
  const auto h = odrive::decode_heartbeat(f, 0);
  ASSERT_TRUE(h);
  EXPECT_EQ(h->axis_error, 1u);
  EXPECT_EQ(static_cast<int>(h->axis_state), 11);
  EXPECT_EQ(bytes(odrive::heartbeat(0, {1, static_cast<odrive::AxisState>(11), 0, 0})),
            (std::vector<int>(std::begin(b), std::end(b))));
}

TEST(OdriveCodec, CommandsHaveTheirLengths) {
  EXPECT_EQ(bytes(odrive::set_axis_state(1, odrive::AxisState::closed_loop_control)),
            (std::vector<int>{0x08, 0x00, 0x00, 0x00}));
  EXPECT_EQ(bytes(odrive::set_controller_mode(1, 1, 1)),
            (std::vector<int>{1, 0, 0, 0, 1, 0, 0, 0}));
  EXPECT_EQ(odrive::estop(1).len, 0);
  EXPECT_EQ(odrive::estop(1).can_id(), 0x22u);
  EXPECT_EQ(odrive::clear_errors(1).can_id(), 0x38u);
  const CanFrame iq = odrive::iq(2, {1.5F, -0.25F});
  const auto d = odrive::decode_iq(iq, 2);
  ASSERT_TRUE(d);
  EXPECT_FLOAT_EQ(d->measured_A, -0.25F);
  EXPECT_TRUE(odrive::request(2, odrive::Cmd::get_iq).rtr());
}

TEST(CanSensorCodec, DecodesEveryTypeAndByteOrder) {
  CanSensorFormat f;
  f.id = 0x190;
  f.byte = 2;
  f.length = 6;
  f.type = CanSensorFormat::Type::i16;
  f.big_endian = true;
  f.scale = 0.01;
  f.offset = 0.5;
  CanFrame fr = CanFrame::classic(0x190, 6);
  fr.data[2] = 0xFF;  // big-endian -2
  fr.data[3] = 0xFE;
  auto v = decode_sensor(f, fr);
  ASSERT_TRUE(v);
  EXPECT_DOUBLE_EQ(*v, -2 * 0.01 + 0.5);
  f.big_endian = false;  // little-endian 0xFEFF = -257
  EXPECT_DOUBLE_EQ(*decode_sensor(f, fr), -257 * 0.01 + 0.5);
  f.sign = -1.0;
  EXPECT_DOUBLE_EQ(*decode_sensor(f, fr), -(-257 * 0.01 + 0.5));
  f.type = CanSensorFormat::Type::f32;
  f.byte = 0;
  f.scale = 1.0;
  f.offset = 0.0;
  f.sign = 1.0;
  const CanFrame e = encode_sensor(f, 12.5);
  EXPECT_DOUBLE_EQ(*decode_sensor(f, e), 12.5);
  // Wrong id, or too short for the field: nothing.
  EXPECT_FALSE(decode_sensor(f, CanFrame::classic(0x191, 6)));
  EXPECT_FALSE(decode_sensor(f, CanFrame::classic(0x190, 3)));
  // Integers saturate and round on encode.
  f.type = CanSensorFormat::Type::i16;
  f.scale = 0.001;
  EXPECT_DOUBLE_EQ(*decode_sensor(f, encode_sensor(f, 1e6)), 32.767);
  EXPECT_DOUBLE_EQ(*decode_sensor(f, encode_sensor(f, 1.0004)), 1.0);
}

}  // namespace
}  // namespace jointrig
