#pragma once
// A rig profile's [can] section (rigs/README.md shows one, rigs/profiles/can_*.toml are two), and
// the bus budget that decides whether the profile's period fits on its bus.
//
//   [can]               interface, bitrate, fd, data_bitrate (FD only), master_node_id,
//                       heartbeat_period_s (the daemon's heartbeat), feedback_deadline_s
//   [can.joint]         the joint motor's drive      } codec = "cia402" | "odrive", node_id,
//   [can.disturbance]   the disturbance actuator's   } scales, sign, feedback, timeouts
//   [can.torque_sensor] the torsion torque sensor (rigs/can/can_sensor.hpp), required
//   [can.accelerometer] a load accelerometer, optional
//
// Every key is checked; an error names it ("can.joint.node_id").

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "rigs/can/can_sensor.hpp"

namespace jointrig {

class TomlReader;

struct CanDeviceConfig {
  enum class Codec : std::uint8_t { cia402, odrive };
  Codec codec = Codec::cia402;
  std::uint8_t node_id = 1;
  /// CiA 402: the motor rated torque (0x6076) that target and actual torque are per mille of
  /// [N m]. Unused by ODrive, which takes N m.
  double rated_torque_Nm = 1.0;
  /// The joint drive's torque constant [N m/A]: i_q = torque / K_t (the [plant] K_t when absent).
  double torque_constant_Nm_A = 1.0;
  /// CiA 402: position counts per turn of the drive's shaft (velocity in counts/s).
  double counts_per_turn = 1.0;
  /// Turns of the drive's shaft per turn of the side it serves (the disturbance actuator at the
  /// load: 1 when direct; its torque is scaled by it too).
  double gear_ratio = 1.0;
  double sign = 1.0;  ///< +1 or -1: maps the drive onto rt_core/core/types.hpp's directions
  bool velocity_feedback = true;    ///< CiA 402: TPDO2 (velocity actual) is mapped
  bool torque_feedback = true;      ///< ODrive: Get_Iq is sent cyclically
  double heartbeat_period_s = 0.1;  ///< the drive's own heartbeat (0x1017; ODrive heartbeat rate)
  /// The drive stops this long after the daemon's last heartbeat (CiA 402 consumer time 0x1016)
  /// or command (ODrive watchdog, configured over USB: axis.config.watchdog_timeout).
  double heartbeat_timeout_s = 0.05;
  double sdo_timeout_s = 0.1;  ///< per SDO request at start-up
};

struct CanConfig {
  std::string interface = "can0";
  std::uint32_t bitrate = 1'000'000;  ///< nominal (arbitration) bit rate [bit/s]
  std::uint32_t data_bitrate = 0;     ///< CAN FD data phase [bit/s] (fd only)
  bool fd = false;
  std::uint8_t master_node_id = 0x7F;  ///< the daemon's node id (its heartbeat 0x700 + id)
  double heartbeat_period_s = 0.01;    ///< the daemon's heartbeat period [s]
  /// read() waits at most this long for a period's feedback frames still missing [s].
  double feedback_deadline_s = 0.0;
  CanDeviceConfig joint;
  CanDeviceConfig disturbance;
  CanSensorFormat torque_sensor;
  std::optional<CanSensorFormat> accelerometer;
};

/// Reads [can] (which must be there); `period_s` and `Kt_Nm_A` are the profile's.
CanConfig read_can_config(TomlReader& r, double period_s, double Kt_Nm_A);

/// One period's frames on the bus, with their worst-case lengths.
struct BusBudget {
  struct Frame {
    std::string name;  ///< "SYNC", "joint RPDO1", ...
    unsigned data_bytes = 0;
    double per_period = 1.0;    ///< frames per control period (heartbeats: period / their period)
    double nominal_bits = 0.0;  ///< bits at the nominal rate, worst-case stuffing
    double data_bits = 0.0;     ///< bits at the data rate (FD with bit-rate switch), else 0
    double time_s = 0.0;        ///< per_period * on-bus time
  };
  std::vector<Frame> frames;
  double period_s = 0.0;
  double busy_s = 0.0;  ///< bus time of one period's frames
  double load = 0.0;    ///< busy_s / period_s
  /// The arithmetic, one frame a line, then the total.
  [[nodiscard]] std::string describe() const;
};

/// Worst-case bits of a classic frame with an 11-bit id and n data bytes, stuff bits included
/// (Davis, Burns, Bril, Lukkien, Real-Time Systems 35(3), 2007, eq. (1)):
///   34 + 8n + 13 + floor((34 + 8n - 1) / 4).
unsigned classic_frame_bits(unsigned data_bytes) noexcept;
/// A CAN FD frame (11-bit id, bit-rate switch) as {nominal-rate bits, data-rate bits}.
struct FdBits {
  unsigned nominal = 0;
  unsigned data = 0;
};
FdBits fd_frame_bits(unsigned data_bytes) noexcept;

/// The budget of `config` at `period_s`.
BusBudget bus_budget(const CanConfig& config, double period_s);
/// The largest bus load a profile may ask for.
inline constexpr double kMaxBusLoad = 0.70;
/// Throws FieldError("rig.period_s") with the arithmetic when the load exceeds kMaxBusLoad.
void check_bus_budget(const CanConfig& config, double period_s);

}  // namespace jointrig
