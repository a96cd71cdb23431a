#pragma once
// CANopen (CiA 301) and the drive profile CiA 402 in cyclic synchronous torque mode (CST, mode
// of operation 10): pure encode/decode of frames, no I/O (tests/rigs/can_codec_test.cpp holds
// the bytes to published examples).
//
// Identifiers (CiA 301's predefined connection set, node id n in 1..127):
//   NMT 0x000, SYNC 0x080, EMCY 0x080+n, TPDO1 0x180+n, RPDO1 0x200+n, TPDO2 0x280+n,
//   SDO request 0x600+n, SDO response 0x580+n, heartbeat 0x700+n.
// The PDO mapping this project configures by SDO at start-up (cia402_startup()):
//   RPDO1  controlword 0x6040 (u16), target torque 0x6071 (i16, per mille of rated torque)
//   TPDO1  statusword 0x6041 (u16), position actual 0x6064 (i32, counts),
//          torque actual 0x6077 (i16, per mille of rated torque)
//   TPDO2  velocity actual 0x606C (i32, counts/s), only where the profile maps it
// all with transmission type 1 (on every SYNC): the drive samples at the SYNC and applies the
// RPDO it last received at the same SYNC.

#include <cstdint>
#include <optional>
#include <vector>

#include "rigs/can/can_frame.hpp"

namespace jointrig::cia402 {

inline constexpr std::uint32_t kNmtId = 0x000;
inline constexpr std::uint32_t kSyncId = 0x080;
inline constexpr std::uint32_t kTpdo1 = 0x180;
inline constexpr std::uint32_t kRpdo1 = 0x200;
inline constexpr std::uint32_t kTpdo2 = 0x280;
inline constexpr std::uint32_t kSdoResponse = 0x580;
inline constexpr std::uint32_t kSdoRequest = 0x600;
inline constexpr std::uint32_t kHeartbeat = 0x700;
inline constexpr std::int8_t kModeCst = 10;

enum class NmtCommand : std::uint8_t {
  start = 0x01,
  stop = 0x02,
  enter_pre_operational = 0x80,
  reset_node = 0x81,
  reset_communication = 0x82,
};
/// NMT state as a heartbeat carries it.
enum class NmtState : std::uint8_t {
  boot_up = 0x00,
  stopped = 0x04,
  operational = 0x05,
  pre_operational = 0x7F,
};

/// NMT command to `node` (0: all nodes).
CanFrame nmt(NmtCommand command, std::uint8_t node) noexcept;
CanFrame sync() noexcept;
CanFrame heartbeat(std::uint8_t node, NmtState state) noexcept;
/// The state of a heartbeat frame from `node`, or nothing when it is not one.
std::optional<NmtState> decode_heartbeat(const CanFrame& f, std::uint8_t node) noexcept;

/// One object-dictionary write (expedited: 1, 2 or 4 bytes).
struct SdoWrite {
  std::uint16_t index = 0;
  std::uint8_t subindex = 0;
  std::uint32_t value = 0;
  std::uint8_t size = 4;  ///< 1, 2 or 4
};
/// Expedited SDO download request (client -> server, 0x600+node).
CanFrame sdo_download(std::uint8_t node, const SdoWrite& w) noexcept;
/// SDO upload request (read an object).
CanFrame sdo_upload(std::uint8_t node, std::uint16_t index, std::uint8_t subindex) noexcept;

struct SdoReply {
  enum class Kind : std::uint8_t {
    download_ok,
    upload_data,
    abort,
    upload_segmented,  ///< segments follow; size: the length when indicated
  } kind = Kind::abort;
  std::uint16_t index = 0;
  std::uint8_t subindex = 0;
  std::uint32_t value = 0;  ///< upload_data: the value; abort: the abort code
  std::uint8_t size = 0;    ///< upload_data: bytes, 0 when not indicated
};
/// A reply of `node`'s SDO server, or nothing when `f` is not one.
std::optional<SdoReply> decode_sdo_reply(const CanFrame& f, std::uint8_t node) noexcept;

// Segmented SDO upload (CiA 301 7.2.4.3.6-7), for objects longer than 4 bytes (0x1008 device
// name, 0x100A software version): the server answers the initiate request with scs = 2, e = 0
// (SdoReply::Kind::upload_segmented, size = the object's length when indicated), then the client
// asks for each segment of up to 7 bytes with a toggle bit that alternates from 0.
/// Upload segment request (ccs = 3) with toggle bit `toggle`.
CanFrame sdo_upload_segment_request(std::uint8_t node, bool toggle) noexcept;
struct SdoSegment {
  bool toggle = false;
  bool last = false;  ///< c: no more segments
  std::uint8_t length = 0;
  std::uint8_t data[7] = {};
};
/// An upload segment response (scs = 0) of `node`'s SDO server, or nothing.
std::optional<SdoSegment> decode_sdo_segment(const CanFrame& f, std::uint8_t node) noexcept;
/// The server side: the toggle bit of an upload segment request to `node`, or nothing.
std::optional<bool> decode_sdo_segment_request(const CanFrame& f, std::uint8_t node) noexcept;
/// The server's initiate response of a segmented upload of `size` bytes.
CanFrame sdo_upload_segmented(std::uint8_t node, std::uint16_t index, std::uint8_t subindex,
                              std::uint32_t size) noexcept;
/// The server's segment response: up to 7 bytes of `data`.
CanFrame sdo_upload_segment(std::uint8_t node, bool toggle, const std::uint8_t* data,
                            std::uint8_t length, bool last) noexcept;
/// The server side (emulators): a request to `node`, or nothing.
struct SdoRequest {
  bool download = false;  ///< true: write (value, size); false: read
  std::uint16_t index = 0;
  std::uint8_t subindex = 0;
  std::uint32_t value = 0;
  std::uint8_t size = 0;
};
std::optional<SdoRequest> decode_sdo_request(const CanFrame& f, std::uint8_t node) noexcept;
CanFrame sdo_download_ok(std::uint8_t node, std::uint16_t index, std::uint8_t subindex) noexcept;
CanFrame sdo_upload_reply(std::uint8_t node, std::uint16_t index, std::uint8_t subindex,
                          std::uint32_t value, std::uint8_t size) noexcept;
CanFrame sdo_abort(std::uint8_t node, std::uint16_t index, std::uint8_t subindex,
                   std::uint32_t code) noexcept;

// Controlword commands (CiA 402, Table "device control commands"; bits 0-3 and 7).
inline constexpr std::uint16_t kCwDisableVoltage = 0x0000;
inline constexpr std::uint16_t kCwShutdown = 0x0006;
inline constexpr std::uint16_t kCwSwitchOn = 0x0007;
inline constexpr std::uint16_t kCwEnableOperation = 0x000F;
inline constexpr std::uint16_t kCwQuickStop = 0x0002;
inline constexpr std::uint16_t kCwFaultReset = 0x0080;

enum class DriveState : std::uint8_t {
  not_ready_to_switch_on,
  switch_on_disabled,
  ready_to_switch_on,
  switched_on,
  operation_enabled,
  quick_stop_active,
  fault_reaction_active,
  fault,
};
const char* to_string(DriveState s) noexcept;
/// The state a statusword reports (CiA 402's statusword bit patterns).
DriveState drive_state(std::uint16_t statusword) noexcept;
/// The statusword bits of a state (the emulator's side; bit 4 voltage enabled, bit 9 remote).
std::uint16_t statusword_of(DriveState s) noexcept;
/// The controlword that moves a drive in `state` one step toward operation enabled (`enable`)
/// or toward switched-off (ready to switch on). `previous` is the last controlword sent: a fault
/// reset needs a rising edge of bit 7, so after 0x0080 comes 0x0000 while the fault remains.
std::uint16_t controlword_toward(DriveState state, bool enable, std::uint16_t previous) noexcept;
/// The state a drive enters on `controlword` (the emulator's state machine). A drive in fault
/// stays there until a rising edge of bit 7 (previous without it).
DriveState next_state(DriveState state, std::uint16_t controlword, std::uint16_t previous) noexcept;

/// Statusword bits.
inline constexpr std::uint16_t kSwFault = 1u << 3;
inline constexpr std::uint16_t kSwWarning = 1u << 7;

/// RPDO1: controlword + target torque [per mille of rated torque].
CanFrame rpdo1(std::uint8_t node, std::uint16_t controlword, std::int16_t torque_permille) noexcept;
struct Rpdo1 {
  std::uint16_t controlword = 0;
  std::int16_t torque_permille = 0;
};
std::optional<Rpdo1> decode_rpdo1(const CanFrame& f, std::uint8_t node) noexcept;

struct Tpdo1 {
  std::uint16_t statusword = 0;
  std::int32_t position_counts = 0;
  std::int16_t torque_permille = 0;
};
CanFrame tpdo1(std::uint8_t node, const Tpdo1& t) noexcept;
std::optional<Tpdo1> decode_tpdo1(const CanFrame& f, std::uint8_t node) noexcept;
CanFrame tpdo2(std::uint8_t node, std::int32_t velocity_counts_s) noexcept;
std::optional<std::int32_t> decode_tpdo2(const CanFrame& f, std::uint8_t node) noexcept;

/// What the start-up configures on one drive (by SDO, in pre-operational).
struct StartupConfig {
  std::uint8_t node = 1;
  std::uint32_t rated_torque_mNm = 1000;      ///< 0x6076, motor rated torque [mN m]
  bool velocity_pdo = true;                   ///< map TPDO2 (velocity actual)
  std::uint16_t heartbeat_producer_ms = 100;  ///< 0x1017
  std::uint8_t master_node = 0x7F;            ///< whose heartbeat the drive consumes
  std::uint16_t heartbeat_consumer_ms = 50;   ///< 0x1016 sub 1: the drive stops after this silence
};
/// The SDO writes of start-up in order: mode of operation CST, rated torque, PDO mappings
/// (each PDO disabled while it is mapped), transmission type 1, heartbeat producer and consumer.
std::vector<SdoWrite> startup_writes(const StartupConfig& c);

}  // namespace jointrig::cia402
