#include "rigs/can/odrive_can.hpp"

namespace jointrig::odrive {

namespace {
bool is(const CanFrame& f, std::uint8_t node, Cmd cmd, std::uint8_t len) noexcept {
  return !f.rtr() && !f.extended() && f.can_id() == frame_id(node, cmd) && f.len == len;
}
}  // namespace

CanFrame set_axis_state(std::uint8_t node, AxisState state) noexcept {
  CanFrame f = CanFrame::classic(frame_id(node, Cmd::set_axis_state), 4);
  put_u32le(&f.data[0], static_cast<std::uint32_t>(state));
  return f;
}

CanFrame set_controller_mode(std::uint8_t node, std::uint32_t control_mode,
                             std::uint32_t input_mode) noexcept {
  CanFrame f = CanFrame::classic(frame_id(node, Cmd::set_controller_mode), 8);
  put_u32le(&f.data[0], control_mode);
  put_u32le(&f.data[4], input_mode);
  return f;
}

CanFrame set_input_torque(std::uint8_t node, float torque_Nm) noexcept {
  CanFrame f = CanFrame::classic(frame_id(node, Cmd::set_input_torque), 4);
  put_f32le(&f.data[0], torque_Nm);
  return f;
}

CanFrame estop(std::uint8_t node) noexcept {
  return CanFrame::classic(frame_id(node, Cmd::estop), 0);
}

CanFrame clear_errors(std::uint8_t node) noexcept {
  return CanFrame::classic(frame_id(node, Cmd::clear_errors), 1);  // Identify = 0
}

CanFrame request(std::uint8_t node, Cmd cmd) noexcept {
  return CanFrame::remote(frame_id(node, cmd), 8);
}

CanFrame heartbeat(std::uint8_t node, const Heartbeat& h) noexcept {
  CanFrame f = CanFrame::classic(frame_id(node, Cmd::heartbeat), 8);
  put_u32le(&f.data[0], h.axis_error);
  f.data[4] = static_cast<std::uint8_t>(h.axis_state);
  f.data[5] = h.procedure_result;
  f.data[6] = h.trajectory_done;
  return f;
}

CanFrame encoder_estimates(std::uint8_t node, const EncoderEstimates& e) noexcept {
  CanFrame f = CanFrame::classic(frame_id(node, Cmd::get_encoder_estimates), 8);
  put_f32le(&f.data[0], e.pos_turns);
  put_f32le(&f.data[4], e.vel_turns_s);
  return f;
}

CanFrame iq(std::uint8_t node, const Iq& i) noexcept {
  CanFrame f = CanFrame::classic(frame_id(node, Cmd::get_iq), 8);
  put_f32le(&f.data[0], i.setpoint_A);
  put_f32le(&f.data[4], i.measured_A);
  return f;
}

CanFrame version(std::uint8_t node, const Version& v) noexcept {
  CanFrame f = CanFrame::classic(frame_id(node, Cmd::get_version), 8);
  const std::uint8_t b[8] = {v.protocol, v.hw_major, v.hw_minor,    v.hw_variant,
                             v.fw_major, v.fw_minor, v.fw_revision, v.fw_unreleased};
  for (int i = 0; i < 8; ++i) f.data[static_cast<std::size_t>(i)] = b[i];
  return f;
}

std::optional<Heartbeat> decode_heartbeat(const CanFrame& f, std::uint8_t node) noexcept {
  if (!is(f, node, Cmd::heartbeat, 8)) return {};
  return Heartbeat{get_u32le(&f.data[0]), static_cast<AxisState>(f.data[4]), f.data[5], f.data[6]};
}

std::optional<EncoderEstimates> decode_encoder_estimates(const CanFrame& f,
                                                         std::uint8_t node) noexcept {
  if (!is(f, node, Cmd::get_encoder_estimates, 8)) return {};
  return EncoderEstimates{get_f32le(&f.data[0]), get_f32le(&f.data[4])};
}

std::optional<Iq> decode_iq(const CanFrame& f, std::uint8_t node) noexcept {
  if (!is(f, node, Cmd::get_iq, 8)) return {};
  return Iq{get_f32le(&f.data[0]), get_f32le(&f.data[4])};
}

std::optional<Version> decode_version(const CanFrame& f, std::uint8_t node) noexcept {
  if (!is(f, node, Cmd::get_version, 8)) return {};
  return Version{f.data[0], f.data[1], f.data[2], f.data[3],
                 f.data[4], f.data[5], f.data[6], f.data[7]};
}

std::optional<float> decode_set_input_torque(const CanFrame& f, std::uint8_t node) noexcept {
  if (!is(f, node, Cmd::set_input_torque, 4)) return {};
  return get_f32le(&f.data[0]);
}

std::optional<AxisState> decode_set_axis_state(const CanFrame& f, std::uint8_t node) noexcept {
  if (!is(f, node, Cmd::set_axis_state, 4)) return {};
  return static_cast<AxisState>(get_u32le(&f.data[0]));
}

}  // namespace jointrig::odrive
