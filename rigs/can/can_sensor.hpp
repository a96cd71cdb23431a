#pragma once
// A configurable decoder for a CAN sensor's frame (a torsion torque sensor, a load
// accelerometer): the value is a field at a byte offset of the frame at `id`, an integer of
// 1, 2 or 4 bytes (signed or not) or an IEEE 754 float, little- or big-endian, mapped to SI by
//   value_SI = sign * (raw * scale + offset).
// Cyclic sensors send on their own every period; on-request sensors answer a remote frame (RTR)
// at `id`, which the rig sends every period. Pure; no I/O.

#include <cstdint>
#include <optional>

#include "rigs/can/can_frame.hpp"

namespace jointrig {

struct CanSensorFormat {
  enum class Type : std::uint8_t { i8, u8, i16, u16, i32, u32, f32 };
  std::uint32_t id = 0;     ///< 11-bit frame id
  std::uint8_t byte = 0;    ///< offset of the field in the payload
  std::uint8_t length = 8;  ///< the frame's payload length (for the bus budget and checks)
  Type type = Type::i32;
  bool big_endian = false;
  double scale = 1.0;   ///< SI units per raw count
  double offset = 0.0;  ///< SI, added after scaling
  double sign = 1.0;    ///< +1 or -1: maps the sensor onto rt_core/core/types.hpp's conventions
  bool on_request = false;

  [[nodiscard]] std::uint8_t field_size() const noexcept;
};

/// The SI value of `f` when it is this sensor's frame (right id, long enough), else nothing.
std::optional<double> decode_sensor(const CanSensorFormat& fmt, const CanFrame& f) noexcept;
/// The frame a sensor sends for `value_SI` (the emulator's side): the inverse, rounded to the
/// nearest count and saturated for integer types.
CanFrame encode_sensor(const CanSensorFormat& fmt, double value_SI) noexcept;

}  // namespace jointrig
