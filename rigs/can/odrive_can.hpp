#pragma once
// ODrive's CANSimple protocol: pure encode/decode, no I/O. The 11-bit identifier is
// node_id << 5 | cmd_id (node 0..63); every value little-endian, floats IEEE 754 single
// (docs.odriverobotics.com, "CAN Protocol"). Torques are in N m at the motor as the ODrive
// computes them with its configured torque constant; positions in turns, velocities in turns/s,
// currents in A.

#include <cstdint>
#include <optional>

#include "rigs/can/can_frame.hpp"

namespace jointrig::odrive {

enum class Cmd : std::uint8_t {
  get_version = 0x00,
  heartbeat = 0x01,
  estop = 0x02,
  get_error = 0x03,
  set_axis_state = 0x07,
  get_encoder_estimates = 0x09,
  set_controller_mode = 0x0B,
  set_input_torque = 0x0E,
  get_iq = 0x14,
  reboot = 0x16,
  clear_errors = 0x18,
};

enum class AxisState : std::uint8_t { undefined = 0, idle = 1, closed_loop_control = 8 };
inline constexpr std::uint32_t kControlModeTorque = 1;
inline constexpr std::uint32_t kInputModePassthrough = 1;
/// Axis_Error bits used here (ODrive firmware 0.6).
inline constexpr std::uint32_t kErrorWatchdogTimerExpired = 0x01000000;
inline constexpr std::uint32_t kErrorEstopRequested = 0x02000000;
inline constexpr std::uint32_t kErrorDrvFault = 0x00000020;

inline constexpr std::uint32_t frame_id(std::uint8_t node, Cmd cmd) noexcept {
  return (static_cast<std::uint32_t>(node & 0x3F) << 5) | static_cast<std::uint32_t>(cmd);
}
/// The node and command of an 11-bit CANSimple identifier.
inline std::uint8_t node_of(std::uint32_t id) noexcept {
  return static_cast<std::uint8_t>((id >> 5) & 0x3F);
}
inline Cmd cmd_of(std::uint32_t id) noexcept {
  return static_cast<Cmd>(id & 0x1F);
}

CanFrame set_axis_state(std::uint8_t node, AxisState state) noexcept;
CanFrame set_controller_mode(std::uint8_t node, std::uint32_t control_mode,
                             std::uint32_t input_mode) noexcept;
CanFrame set_input_torque(std::uint8_t node, float torque_Nm) noexcept;
CanFrame estop(std::uint8_t node) noexcept;
CanFrame clear_errors(std::uint8_t node) noexcept;
/// A remote request for a Get_ message (answered with the same id).
CanFrame request(std::uint8_t node, Cmd cmd) noexcept;

struct Heartbeat {
  std::uint32_t axis_error = 0;
  AxisState axis_state = AxisState::undefined;
  std::uint8_t procedure_result = 0;
  std::uint8_t trajectory_done = 0;
};
struct EncoderEstimates {
  float pos_turns = 0.0F;
  float vel_turns_s = 0.0F;
};
struct Iq {
  float setpoint_A = 0.0F;
  float measured_A = 0.0F;
};
struct Version {
  std::uint8_t protocol = 0, hw_major = 0, hw_minor = 0, hw_variant = 0;
  std::uint8_t fw_major = 0, fw_minor = 0, fw_revision = 0, fw_unreleased = 0;
};

CanFrame heartbeat(std::uint8_t node, const Heartbeat& h) noexcept;
CanFrame encoder_estimates(std::uint8_t node, const EncoderEstimates& e) noexcept;
CanFrame iq(std::uint8_t node, const Iq& i) noexcept;
CanFrame version(std::uint8_t node, const Version& v) noexcept;

std::optional<Heartbeat> decode_heartbeat(const CanFrame& f, std::uint8_t node) noexcept;
std::optional<EncoderEstimates> decode_encoder_estimates(const CanFrame& f,
                                                         std::uint8_t node) noexcept;
std::optional<Iq> decode_iq(const CanFrame& f, std::uint8_t node) noexcept;
std::optional<Version> decode_version(const CanFrame& f, std::uint8_t node) noexcept;
/// The torque of a Set_Input_Torque frame to `node` (the emulator's side).
std::optional<float> decode_set_input_torque(const CanFrame& f, std::uint8_t node) noexcept;
std::optional<AxisState> decode_set_axis_state(const CanFrame& f, std::uint8_t node) noexcept;

}  // namespace jointrig::odrive
