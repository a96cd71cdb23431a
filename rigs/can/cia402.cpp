#include "rigs/can/cia402.hpp"

namespace jointrig::cia402 {

CanFrame nmt(NmtCommand command, std::uint8_t node) noexcept {
  CanFrame f = CanFrame::classic(kNmtId, 2);
  f.data[0] = static_cast<std::uint8_t>(command);
  f.data[1] = node;
  return f;
}

CanFrame sync() noexcept {
  return CanFrame::classic(kSyncId, 0);
}

CanFrame heartbeat(std::uint8_t node, NmtState state) noexcept {
  CanFrame f = CanFrame::classic(kHeartbeat + node, 1);
  f.data[0] = static_cast<std::uint8_t>(state);
  return f;
}

std::optional<NmtState> decode_heartbeat(const CanFrame& f, std::uint8_t node) noexcept {
  if (f.rtr() || f.extended() || f.can_id() != kHeartbeat + node || f.len != 1) return {};
  return static_cast<NmtState>(f.data[0] & 0x7F);  // bit 7 is the toggle of node guarding
}

CanFrame sdo_download(std::uint8_t node, const SdoWrite& w) noexcept {
  CanFrame f = CanFrame::classic(kSdoRequest + node, 8);
  // ccs = 1 (initiate download), e = 1 (expedited), s = 1 (size indicated), n = 4 - size.
  const std::uint8_t n = static_cast<std::uint8_t>(4 - w.size);
  f.data[0] = static_cast<std::uint8_t>(0x23 | (n << 2));
  put_u16le(&f.data[1], w.index);
  f.data[3] = w.subindex;
  put_u32le(&f.data[4], w.size == 4 ? w.value : (w.value & ((1u << (8 * w.size)) - 1)));
  return f;
}

CanFrame sdo_upload(std::uint8_t node, std::uint16_t index, std::uint8_t subindex) noexcept {
  CanFrame f = CanFrame::classic(kSdoRequest + node, 8);
  f.data[0] = 0x40;  // ccs = 2, initiate upload
  put_u16le(&f.data[1], index);
  f.data[3] = subindex;
  return f;
}

std::optional<SdoReply> decode_sdo_reply(const CanFrame& f, std::uint8_t node) noexcept {
  if (f.rtr() || f.extended() || f.can_id() != kSdoResponse + node || f.len != 8) return {};
  SdoReply r;
  r.index = get_u16le(&f.data[1]);
  r.subindex = f.data[3];
  const std::uint8_t cmd = f.data[0];
  if (cmd == 0x60) {
    r.kind = SdoReply::Kind::download_ok;
  } else if (cmd == 0x80) {
    r.kind = SdoReply::Kind::abort;
    r.value = get_u32le(&f.data[4]);
  } else if ((cmd & 0xE0) == 0x40 && (cmd & 0x02) != 0) {  // scs = 2, expedited
    r.kind = SdoReply::Kind::upload_data;
    r.size = (cmd & 0x01) != 0 ? static_cast<std::uint8_t>(4 - ((cmd >> 2) & 0x03)) : 0;
    r.value = get_u32le(&f.data[4]);
    if (r.size != 0 && r.size < 4) r.value &= (1u << (8 * r.size)) - 1;
  } else if ((cmd & 0xE2) == 0x40) {  // scs = 2, e = 0: a segmented upload follows
    r.kind = SdoReply::Kind::upload_segmented;
    r.value = (cmd & 0x01) != 0 ? get_u32le(&f.data[4]) : 0;
    r.size = 0;
  } else {
    return {};
  }
  return r;
}

CanFrame sdo_upload_segment_request(std::uint8_t node, bool toggle) noexcept {
  CanFrame f = CanFrame::classic(kSdoRequest + node, 8);
  f.data[0] = static_cast<std::uint8_t>(0x60 | (toggle ? 0x10 : 0x00));  // ccs = 3
  return f;
}

std::optional<SdoSegment> decode_sdo_segment(const CanFrame& f, std::uint8_t node) noexcept {
  if (f.rtr() || f.extended() || f.can_id() != kSdoResponse + node || f.len != 8) return {};
  const std::uint8_t cmd = f.data[0];
  if ((cmd & 0xE0) != 0x00) return {};  // scs = 0
  SdoSegment s;
  s.toggle = (cmd & 0x10) != 0;
  s.last = (cmd & 0x01) != 0;
  s.length = static_cast<std::uint8_t>(7 - ((cmd >> 1) & 0x07));
  for (int i = 0; i < 7; ++i) s.data[i] = f.data[1 + i];
  return s;
}

std::optional<bool> decode_sdo_segment_request(const CanFrame& f, std::uint8_t node) noexcept {
  if (f.rtr() || f.extended() || f.can_id() != kSdoRequest + node || f.len != 8) return {};
  if ((f.data[0] & 0xEF) != 0x60) return {};
  return (f.data[0] & 0x10) != 0;
}

CanFrame sdo_upload_segmented(std::uint8_t node, std::uint16_t index, std::uint8_t subindex,
                              std::uint32_t size) noexcept {
  CanFrame f = CanFrame::classic(kSdoResponse + node, 8);
  f.data[0] = 0x41;  // scs = 2, e = 0, s = 1
  put_u16le(&f.data[1], index);
  f.data[3] = subindex;
  put_u32le(&f.data[4], size);
  return f;
}

CanFrame sdo_upload_segment(std::uint8_t node, bool toggle, const std::uint8_t* data,
                            std::uint8_t length, bool last) noexcept {
  CanFrame f = CanFrame::classic(kSdoResponse + node, 8);
  const auto n = static_cast<std::uint8_t>(length > 7 ? 0 : 7 - length);
  f.data[0] = static_cast<std::uint8_t>((toggle ? 0x10 : 0x00) | (n << 1) | (last ? 0x01 : 0x00));
  for (std::uint8_t i = 0; i < length && i < 7; ++i) f.data[1 + i] = data[i];
  return f;
}

std::optional<SdoRequest> decode_sdo_request(const CanFrame& f, std::uint8_t node) noexcept {
  if (f.rtr() || f.extended() || f.can_id() != kSdoRequest + node || f.len != 8) return {};
  SdoRequest r;
  r.index = get_u16le(&f.data[1]);
  r.subindex = f.data[3];
  const std::uint8_t cmd = f.data[0];
  if ((cmd & 0xE0) == 0x20 && (cmd & 0x02) != 0) {
    r.download = true;
    r.size = (cmd & 0x01) != 0 ? static_cast<std::uint8_t>(4 - ((cmd >> 2) & 0x03)) : 4;
    r.value = get_u32le(&f.data[4]);
    if (r.size < 4) r.value &= (1u << (8 * r.size)) - 1;
    return r;
  }
  if (cmd == 0x40) return r;
  return {};
}

CanFrame sdo_download_ok(std::uint8_t node, std::uint16_t index, std::uint8_t subindex) noexcept {
  CanFrame f = CanFrame::classic(kSdoResponse + node, 8);
  f.data[0] = 0x60;
  put_u16le(&f.data[1], index);
  f.data[3] = subindex;
  return f;
}

CanFrame sdo_upload_reply(std::uint8_t node, std::uint16_t index, std::uint8_t subindex,
                          std::uint32_t value, std::uint8_t size) noexcept {
  CanFrame f = CanFrame::classic(kSdoResponse + node, 8);
  f.data[0] = static_cast<std::uint8_t>(0x43 | ((4 - size) << 2));
  put_u16le(&f.data[1], index);
  f.data[3] = subindex;
  put_u32le(&f.data[4], value);
  return f;
}

CanFrame sdo_abort(std::uint8_t node, std::uint16_t index, std::uint8_t subindex,
                   std::uint32_t code) noexcept {
  CanFrame f = CanFrame::classic(kSdoResponse + node, 8);
  f.data[0] = 0x80;
  put_u16le(&f.data[1], index);
  f.data[3] = subindex;
  put_u32le(&f.data[4], code);
  return f;
}

const char* to_string(DriveState s) noexcept {
  switch (s) {
    case DriveState::not_ready_to_switch_on:
      return "not_ready_to_switch_on";
    case DriveState::switch_on_disabled:
      return "switch_on_disabled";
    case DriveState::ready_to_switch_on:
      return "ready_to_switch_on";
    case DriveState::switched_on:
      return "switched_on";
    case DriveState::operation_enabled:
      return "operation_enabled";
    case DriveState::quick_stop_active:
      return "quick_stop_active";
    case DriveState::fault_reaction_active:
      return "fault_reaction_active";
    case DriveState::fault:
      return "fault";
  }
  return "?";
}

DriveState drive_state(std::uint16_t sw) noexcept {
  switch (sw & 0x6F) {
    case 0x21:
      return DriveState::ready_to_switch_on;
    case 0x23:
      return DriveState::switched_on;
    case 0x27:
      return DriveState::operation_enabled;
    case 0x07:
      return DriveState::quick_stop_active;
    default:
      break;
  }
  switch (sw & 0x4F) {
    case 0x00:
      return DriveState::not_ready_to_switch_on;
    case 0x40:
      return DriveState::switch_on_disabled;
    case 0x0F:
      return DriveState::fault_reaction_active;
    case 0x08:
      return DriveState::fault;
    default:
      return DriveState::not_ready_to_switch_on;
  }
}

std::uint16_t statusword_of(DriveState s) noexcept {
  constexpr std::uint16_t kRemote = 1u << 9;
  constexpr std::uint16_t kVoltage = 1u << 4;
  switch (s) {
    case DriveState::not_ready_to_switch_on:
      return 0x0000;
    case DriveState::switch_on_disabled:
      return kRemote | 0x40;
    case DriveState::ready_to_switch_on:
      return kRemote | kVoltage | 0x21;
    case DriveState::switched_on:
      return kRemote | kVoltage | 0x23;
    case DriveState::operation_enabled:
      return kRemote | kVoltage | 0x27;
    case DriveState::quick_stop_active:
      return kRemote | kVoltage | 0x07;
    case DriveState::fault_reaction_active:
      return kRemote | kVoltage | 0x0F;
    case DriveState::fault:
      return kRemote | kVoltage | 0x08;
  }
  return 0;
}

std::uint16_t controlword_toward(DriveState state, bool enable, std::uint16_t previous) noexcept {
  switch (state) {
    case DriveState::fault:
      return (previous & kCwFaultReset) != 0 ? kCwDisableVoltage : kCwFaultReset;
    case DriveState::fault_reaction_active:
    case DriveState::not_ready_to_switch_on:
    case DriveState::quick_stop_active:
      return kCwDisableVoltage;
    case DriveState::switch_on_disabled:
      return kCwShutdown;
    case DriveState::ready_to_switch_on:
      return enable ? kCwSwitchOn : kCwShutdown;
    case DriveState::switched_on:
    case DriveState::operation_enabled:
      return enable ? kCwEnableOperation : kCwShutdown;
  }
  return kCwDisableVoltage;
}

DriveState next_state(DriveState s, std::uint16_t cw, std::uint16_t previous) noexcept {
  using D = DriveState;
  if (s == D::fault) {
    const bool rising = (cw & kCwFaultReset) != 0 && (previous & kCwFaultReset) == 0;
    return rising ? D::switch_on_disabled : D::fault;
  }
  if (s == D::fault_reaction_active || s == D::not_ready_to_switch_on) return s;
  if ((cw & kCwFaultReset) != 0) return s;  // bit 7 outside fault: no command
  const bool disable_voltage = (cw & 0x02) == 0;
  const bool quick_stop = !disable_voltage && (cw & 0x04) == 0;
  if (disable_voltage) return D::switch_on_disabled;  // transitions 7, 9, 10, 12
  if (quick_stop) {                                   // transitions 7, 10, 11
    return s == D::operation_enabled || s == D::quick_stop_active ? D::quick_stop_active
                                                                  : D::switch_on_disabled;
  }
  const bool switch_on = (cw & 0x01) != 0;
  const bool enable = (cw & 0x08) != 0;
  if (!switch_on) {  // shutdown: transitions 2, 6, 8
    return s == D::quick_stop_active ? s : D::ready_to_switch_on;
  }
  switch (s) {
    case D::switch_on_disabled:
      return s;                  // switch on needs ready to switch on first
    case D::ready_to_switch_on:  // 3 (+4)
    case D::switched_on:         // 4
    case D::operation_enabled:   // 5
      return enable ? D::operation_enabled : D::switched_on;
    case D::quick_stop_active:
      return enable ? D::operation_enabled : s;  // 16
    default:
      return s;
  }
}

CanFrame rpdo1(std::uint8_t node, std::uint16_t controlword,
               std::int16_t torque_permille) noexcept {
  CanFrame f = CanFrame::classic(kRpdo1 + node, 4);
  put_u16le(&f.data[0], controlword);
  put_u16le(&f.data[2], static_cast<std::uint16_t>(torque_permille));
  return f;
}

std::optional<Rpdo1> decode_rpdo1(const CanFrame& f, std::uint8_t node) noexcept {
  if (f.rtr() || f.extended() || f.can_id() != kRpdo1 + node || f.len != 4) return {};
  return Rpdo1{get_u16le(&f.data[0]), static_cast<std::int16_t>(get_u16le(&f.data[2]))};
}

CanFrame tpdo1(std::uint8_t node, const Tpdo1& t) noexcept {
  CanFrame f = CanFrame::classic(kTpdo1 + node, 8);
  put_u16le(&f.data[0], t.statusword);
  put_u32le(&f.data[2], static_cast<std::uint32_t>(t.position_counts));
  put_u16le(&f.data[6], static_cast<std::uint16_t>(t.torque_permille));
  return f;
}

std::optional<Tpdo1> decode_tpdo1(const CanFrame& f, std::uint8_t node) noexcept {
  if (f.rtr() || f.extended() || f.can_id() != kTpdo1 + node || f.len != 8) return {};
  return Tpdo1{get_u16le(&f.data[0]), static_cast<std::int32_t>(get_u32le(&f.data[2])),
               static_cast<std::int16_t>(get_u16le(&f.data[6]))};
}

CanFrame tpdo2(std::uint8_t node, std::int32_t velocity_counts_s) noexcept {
  CanFrame f = CanFrame::classic(kTpdo2 + node, 4);
  put_u32le(&f.data[0], static_cast<std::uint32_t>(velocity_counts_s));
  return f;
}

std::optional<std::int32_t> decode_tpdo2(const CanFrame& f, std::uint8_t node) noexcept {
  if (f.rtr() || f.extended() || f.can_id() != kTpdo2 + node || f.len != 4) return {};
  return static_cast<std::int32_t>(get_u32le(&f.data[0]));
}

std::vector<SdoWrite> startup_writes(const StartupConfig& c) {
  const std::uint32_t n = c.node;
  constexpr std::uint32_t kDisabled = 0x80000000u;  // COB-ID bit 31: PDO not valid
  std::vector<SdoWrite> w = {
      {0x6060, 0, static_cast<std::uint8_t>(kModeCst), 1},  // modes of operation: CST
      {0x6076, 0, c.rated_torque_mNm, 4},                   // motor rated torque [mN m]
      // RPDO1: controlword, target torque; on every SYNC.
      {0x1400, 1, kDisabled | (kRpdo1 + n), 4},
      {0x1600, 0, 0, 1},
      {0x1600, 1, 0x60400010, 4},
      {0x1600, 2, 0x60710010, 4},
      {0x1600, 0, 2, 1},
      {0x1400, 2, 1, 1},
      {0x1400, 1, kRpdo1 + n, 4},
      // TPDO1: statusword, position actual, torque actual; on every SYNC.
      {0x1800, 1, kDisabled | (kTpdo1 + n), 4},
      {0x1A00, 0, 0, 1},
      {0x1A00, 1, 0x60410010, 4},
      {0x1A00, 2, 0x60640020, 4},
      {0x1A00, 3, 0x60770010, 4},
      {0x1A00, 0, 3, 1},
      {0x1800, 2, 1, 1},
      {0x1800, 1, kTpdo1 + n, 4},
      // TPDO2: velocity actual, or disabled.
      {0x1801, 1, kDisabled | (kTpdo2 + n), 4},
  };
  if (c.velocity_pdo) {
    w.push_back({0x1A01, 0, 0, 1});
    w.push_back({0x1A01, 1, 0x606C0020, 4});
    w.push_back({0x1A01, 0, 1, 1});
    w.push_back({0x1801, 2, 1, 1});
    w.push_back({0x1801, 1, kTpdo2 + n, 4});
  }
  // Heartbeat producer [ms], and consumer: the drive stops when the master falls silent.
  w.push_back({0x1017, 0, c.heartbeat_producer_ms, 2});
  w.push_back(
      {0x1016, 1, (static_cast<std::uint32_t>(c.master_node) << 16) | c.heartbeat_consumer_ms, 4});
  return w;
}

}  // namespace jointrig::cia402
