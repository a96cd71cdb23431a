#include "rigs/can/can_config.hpp"

#include <cmath>
#include <cstdio>
#include <set>
#include <sstream>

#include "rigs/can/cia402.hpp"
#include "rigs/can/odrive_can.hpp"
#include "rigs/profile/profile.hpp"
#include "rigs/profile/toml_reader.hpp"
#include "rt_core/core/check.hpp"

namespace jointrig {

namespace {

long long required_integer(TomlReader& r, const std::string& key, long long min, long long max) {
  if (!r.has(key)) r.fail(key, "missing");
  return r.integer_or(key, 0, min, max);
}

double read_sign(TomlReader& r, const std::string& key) {
  const long long s = r.integer_or(key, 1, -1, 1);
  if (s == 0) r.fail(key, "must be 1 or -1");
  return static_cast<double>(s);
}

CanDeviceConfig read_device(TomlReader& r, const std::string& t, bool joint, double Kt) {
  if (!r.has(t)) r.fail(t, "missing (a [" + t + "] table: codec, node_id, ...)");
  CanDeviceConfig d;
  const std::string codec = r.string(t + ".codec");
  if (codec == "cia402") {
    d.codec = CanDeviceConfig::Codec::cia402;
  } else if (codec == "odrive") {
    d.codec = CanDeviceConfig::Codec::odrive;
  } else {
    r.fail(t + ".codec", "must be \"cia402\" or \"odrive\" (got \"" + codec + "\")");
  }
  const bool cia = d.codec == CanDeviceConfig::Codec::cia402;
  d.node_id =
      static_cast<std::uint8_t>(required_integer(r, t + ".node_id", cia ? 1 : 0, cia ? 127 : 63));
  if (cia) {
    d.rated_torque_Nm = r.positive(t + ".rated_torque_Nm");
    d.counts_per_turn = r.positive(t + ".counts_per_turn");
    d.velocity_feedback = r.boolean_or(t + ".velocity_feedback", true);
  } else {
    d.torque_feedback = r.boolean_or(t + ".torque_feedback", true);
  }
  if (joint) {
    d.torque_constant_Nm_A = r.positive_or(t + ".torque_constant_Nm_A", Kt);
  } else if (!cia && d.torque_feedback) {
    d.torque_constant_Nm_A = r.positive(t + ".torque_constant_Nm_A");
  }
  if (joint && cia && !d.velocity_feedback) {
    r.fail(t + ".velocity_feedback", "must be true for the joint drive (omega_m is required)");
  }
  if (joint && !cia && !d.torque_feedback) {
    r.fail(t + ".torque_feedback", "must be true for the joint drive (i_q is required)");
  }
  d.gear_ratio = r.positive_or(t + ".gear_ratio", 1.0);
  d.sign = read_sign(r, t + ".sign");
  d.heartbeat_period_s = r.positive_or(t + ".heartbeat_period_s", 0.1);
  d.heartbeat_timeout_s = r.positive(t + ".heartbeat_timeout_s");
  d.sdo_timeout_s = r.positive_or(t + ".sdo_timeout_s", 0.1);
  if (cia && (d.heartbeat_period_s * 1000.0 > 65535.0 || d.heartbeat_timeout_s * 1000.0 > 65535.0 ||
              d.heartbeat_timeout_s < 0.001)) {
    r.fail(t + ".heartbeat_timeout_s", "must be between 0.001 and 65.535 s (CiA 301 ms fields)");
  }
  return d;
}

CanSensorFormat read_sensor(TomlReader& r, const std::string& t) {
  CanSensorFormat s;
  s.id = static_cast<std::uint32_t>(required_integer(r, t + ".id", 1, 0x7FF));
  s.length = static_cast<std::uint8_t>(r.integer_or(t + ".length", 8, 1, 8));
  s.byte = static_cast<std::uint8_t>(r.integer_or(t + ".byte", 0, 0, 7));
  const std::string type = r.string(t + ".type");
  static const std::pair<const char*, CanSensorFormat::Type> kTypes[] = {
      {"i8", CanSensorFormat::Type::i8},   {"u8", CanSensorFormat::Type::u8},
      {"i16", CanSensorFormat::Type::i16}, {"u16", CanSensorFormat::Type::u16},
      {"i32", CanSensorFormat::Type::i32}, {"u32", CanSensorFormat::Type::u32},
      {"f32", CanSensorFormat::Type::f32}};
  bool found = false;
  for (const auto& [name, ty] : kTypes) {
    if (type == name) {
      s.type = ty;
      found = true;
    }
  }
  if (!found) r.fail(t + ".type", "must be one of i8, u8, i16, u16, i32, u32, f32");
  const std::string order = r.string_or(t + ".byte_order", "little");
  if (order != "little" && order != "big") r.fail(t + ".byte_order", "must be little or big");
  s.big_endian = order == "big";
  if (s.byte + s.field_size() > s.length) {
    r.fail(t + ".byte", "the " + type + " field at byte " + std::to_string(s.byte) +
                            " does not fit in a " + std::to_string(s.length) + "-byte frame");
  }
  s.scale = r.finite(t + ".scale");
  if (s.scale == 0.0) r.fail(t + ".scale", "must not be zero");
  s.offset = r.finite(t + ".offset");
  s.sign = read_sign(r, t + ".sign");
  const std::string mode = r.string_or(t + ".mode", "cyclic");
  if (mode != "cyclic" && mode != "on_request") r.fail(t + ".mode", "must be cyclic or on_request");
  s.on_request = mode == "on_request";
  return s;
}

// The ids a device uses (its commands and feedback), for the overlap check.
void device_ids(const CanDeviceConfig& d, std::vector<std::uint32_t>& out) {
  const std::uint32_t n = d.node_id;
  if (d.codec == CanDeviceConfig::Codec::cia402) {
    for (std::uint32_t base : {cia402::kTpdo1, cia402::kRpdo1, cia402::kTpdo2, cia402::kSdoResponse,
                               cia402::kSdoRequest, cia402::kHeartbeat, cia402::kSyncId}) {
      out.push_back(base + n);
    }
  } else {
    for (std::uint32_t c = 0; c < 32; ++c) out.push_back((n << 5) | c);
  }
}

}  // namespace

CanConfig read_can_config(TomlReader& r, double period_s, double Kt) {
  CanConfig c;
  c.interface = r.string("can.interface");
  c.bitrate = static_cast<std::uint32_t>(required_integer(r, "can.bitrate", 10'000, 1'000'000));
  c.fd = r.boolean_or("can.fd", false);
  if (c.fd) {
    c.data_bitrate =
        static_cast<std::uint32_t>(required_integer(r, "can.data_bitrate", c.bitrate, 12'000'000));
  } else if (r.has("can.data_bitrate")) {
    r.fail("can.data_bitrate", "is for CAN FD only (set can.fd = true, or remove it)");
  }
  c.master_node_id = static_cast<std::uint8_t>(r.integer_or("can.master_node_id", 0x7F, 1, 127));
  c.heartbeat_period_s = r.positive_or("can.heartbeat_period_s", 0.01);
  c.feedback_deadline_s = r.positive_or("can.feedback_deadline_s", 0.5 * period_s);
  if (c.feedback_deadline_s >= period_s) {
    r.fail("can.feedback_deadline_s", "must be shorter than rig.period_s (" +
                                          format_number(period_s) +
                                          " s): the tick never waits "
                                          "past its period");
  }
  c.joint = read_device(r, "can.joint", true, Kt);
  c.disturbance = read_device(r, "can.disturbance", false, Kt);
  if (!r.has("can.torque_sensor")) r.fail("can.torque_sensor", "missing");
  c.torque_sensor = read_sensor(r, "can.torque_sensor");
  if (r.has("can.accelerometer")) c.accelerometer = read_sensor(r, "can.accelerometer");

  // Heartbeats must come faster than the drives' timeouts.
  for (const auto* d : {&c.joint, &c.disturbance}) {
    const std::string t = d == &c.joint ? "can.joint" : "can.disturbance";
    const double feed =
        d->codec == CanDeviceConfig::Codec::cia402 ? c.heartbeat_period_s : period_s;
    if (d->heartbeat_timeout_s < 2.0 * feed) {
      r.fail(t + ".heartbeat_timeout_s",
             "must be at least twice the daemon's heartbeat (" + format_number(feed) + " s)");
    }
  }
  // No two devices on the same identifiers.
  std::vector<std::uint32_t> joint_ids;
  std::vector<std::uint32_t> dist_ids;
  device_ids(c.joint, joint_ids);
  device_ids(c.disturbance, dist_ids);
  for (auto id : dist_ids) {
    if (id == cia402::kSyncId + c.disturbance.node_id) continue;
    for (auto j : joint_ids) {
      if (id == j) r.fail("can.disturbance.node_id", "shares CAN ids with can.joint's node");
    }
  }
  for (const auto* s : {&c.torque_sensor, c.accelerometer ? &*c.accelerometer : nullptr}) {
    if (s == nullptr) continue;
    const std::string t = s == &c.torque_sensor ? "can.torque_sensor.id" : "can.accelerometer.id";
    for (const auto& ids : {joint_ids, dist_ids}) {
      for (auto id : ids) {
        if (id == s->id) r.fail(t, "is an id of a drive's node");
      }
    }
    if (s->id == cia402::kSyncId || s->id == cia402::kNmtId ||
        s->id == cia402::kHeartbeat + c.master_node_id) {
      r.fail(t, "is the SYNC, NMT or the daemon's heartbeat id");
    }
  }
  if (c.accelerometer && c.accelerometer->id == c.torque_sensor.id) {
    r.fail("can.accelerometer.id", "is the torque sensor's id");
  }
  return c;
}

unsigned classic_frame_bits(unsigned n) noexcept {
  const unsigned g = 34;  // SOF, 11-bit id, RTR, IDE, r0, DLC, CRC (15): the stuffed part
  return g + 8 * n + 13 + (g + 8 * n - 1) / 4;
}

namespace {
unsigned fd_payload(unsigned n) noexcept {
  for (unsigned s : {0u, 1u, 2u, 3u, 4u, 5u, 6u, 7u, 8u, 12u, 16u, 20u, 24u, 32u, 48u, 64u}) {
    if (n <= s) return s;
  }
  return 64;
}
}  // namespace

FdBits fd_frame_bits(unsigned n) noexcept {
  // ISO 11898-1:2015 FD base format with BRS. Nominal rate: SOF, 11-bit id, RRS, IDE, FDF, res,
  // BRS (17 bits, worst-case dynamic stuffing floor(16/4) = 4), then CRC delimiter, ACK slot,
  // ACK delimiter, EOF (7) and intermission (3). Data rate: ESI, DLC (4), the data, worst-case
  // dynamic stuffing up to the CRC, stuff count (4) and CRC (17 up to 16 bytes, else 21) with a
  // fixed stuff bit every 4 bits (ceil((4 + crc) / 4)).
  const unsigned d = fd_payload(n);
  const unsigned crc = d <= 16 ? 17 : 21;
  const unsigned dynamic = 5 + 8 * d;
  FdBits b;
  b.nominal = 17 + 4 + 13;
  b.data = dynamic + (dynamic - 1) / 4 + 4 + crc + (4 + crc + 3) / 4;
  return b;
}

BusBudget bus_budget(const CanConfig& c, double period_s) {
  BusBudget b;
  b.period_s = period_s;
  auto add = [&](std::string name, unsigned bytes, double per_period) {
    BusBudget::Frame f;
    f.name = std::move(name);
    f.data_bytes = bytes;
    f.per_period = per_period;
    if (c.fd) {
      const FdBits bits = fd_frame_bits(bytes);
      f.nominal_bits = bits.nominal;
      f.data_bits = bits.data;
      f.time_s = per_period * (bits.nominal / static_cast<double>(c.bitrate) +
                               bits.data / static_cast<double>(c.data_bitrate));
    } else {
      f.nominal_bits = classic_frame_bits(bytes);
      f.time_s = per_period * f.nominal_bits / static_cast<double>(c.bitrate);
    }
    b.frames.push_back(std::move(f));
  };
  const bool any_cia = c.joint.codec == CanDeviceConfig::Codec::cia402 ||
                       c.disturbance.codec == CanDeviceConfig::Codec::cia402;
  if (any_cia) {
    add("SYNC", 0, 1.0);
    add("daemon heartbeat", 1, period_s / c.heartbeat_period_s);
  }
  for (const auto* d : {&c.joint, &c.disturbance}) {
    const std::string who = d == &c.joint ? "joint " : "disturbance ";
    if (d->codec == CanDeviceConfig::Codec::cia402) {
      add(who + "RPDO1", 4, 1.0);
      add(who + "TPDO1", 8, 1.0);
      if (d->velocity_feedback) add(who + "TPDO2", 4, 1.0);
      add(who + "heartbeat", 1, period_s / d->heartbeat_period_s);
    } else {
      add(who + "Set_Input_Torque", 4, 1.0);
      add(who + "Get_Encoder_Estimates", 8, 1.0);
      if (d->torque_feedback) add(who + "Get_Iq", 8, 1.0);
      add(who + "Heartbeat", 8, period_s / d->heartbeat_period_s);
    }
  }
  for (const auto* s : {&c.torque_sensor, c.accelerometer ? &*c.accelerometer : nullptr}) {
    if (s == nullptr) continue;
    const std::string who = s == &c.torque_sensor ? "torque sensor" : "accelerometer";
    if (s->on_request) add(who + " request (RTR)", 0, 1.0);
    add(who, s->length, 1.0);
  }
  for (const auto& f : b.frames) b.busy_s += f.time_s;
  b.load = b.busy_s / period_s;
  return b;
}

std::string BusBudget::describe() const {
  std::ostringstream o;
  char line[160];
  for (const auto& f : frames) {
    if (f.data_bits > 0) {
      std::snprintf(line, sizeof line, "  %-34s %2u B  %3.0f + %3.0f bits x %.3g = %6.2f us\n",
                    f.name.c_str(), f.data_bytes, f.nominal_bits, f.data_bits, f.per_period,
                    f.time_s * 1e6);
    } else {
      std::snprintf(line, sizeof line, "  %-34s %2u B  %3.0f bits x %.3g = %6.2f us\n",
                    f.name.c_str(), f.data_bytes, f.nominal_bits, f.per_period, f.time_s * 1e6);
    }
    o << line;
  }
  std::snprintf(line, sizeof line, "  total %.2f us per period of %.2f us = %.1f %% bus load",
                busy_s * 1e6, period_s * 1e6, load * 100.0);
  o << line;
  return o.str();
}

void check_bus_budget(const CanConfig& c, double period_s) {
  const BusBudget b = bus_budget(c, period_s);
  if (b.load <= kMaxBusLoad) return;
  std::ostringstream o;
  o << "rig.period_s: " << format_number(period_s) << " s (" << format_number(1.0 / period_s)
    << " Hz) does not fit on the " << (c.fd ? "CAN FD" : "classic CAN") << " bus at "
    << c.bitrate / 1000 << " kbit/s";
  if (c.fd) o << " (data " << c.data_bitrate / 1000 << " kbit/s)";
  o << ": worst-case stuffed frames of one period (bits x frames per period):\n"
    << b.describe() << ", above the " << kMaxBusLoad * 100.0 << " % limit";
  throw ProfileError(o.str(), "rig.period_s");
}

}  // namespace jointrig
