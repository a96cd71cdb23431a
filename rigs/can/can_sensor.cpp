#include "rigs/can/can_sensor.hpp"

#include <cmath>
#include <cstring>
#include <limits>

namespace jointrig {

std::uint8_t CanSensorFormat::field_size() const noexcept {
  switch (type) {
    case Type::i8:
    case Type::u8:
      return 1;
    case Type::i16:
    case Type::u16:
      return 2;
    default:
      return 4;
  }
}

namespace {
std::uint32_t read_raw(const std::uint8_t* p, std::uint8_t n, bool big) noexcept {
  std::uint32_t v = 0;
  for (std::uint8_t i = 0; i < n; ++i) {
    const std::uint32_t b = p[big ? i : n - 1 - i];
    v = (v << 8) | b;
  }
  return v;
}
void write_raw(std::uint8_t* p, std::uint8_t n, bool big, std::uint32_t v) noexcept {
  for (std::uint8_t i = 0; i < n; ++i) {
    const auto b = static_cast<std::uint8_t>(v >> (8 * i));
    p[big ? n - 1 - i : i] = b;
  }
}
template <typename T>
std::uint32_t saturate(double x) noexcept {
  const double lo = static_cast<double>(std::numeric_limits<T>::min());
  const double hi = static_cast<double>(std::numeric_limits<T>::max());
  const double r = std::nearbyint(std::fmin(std::fmax(x, lo), hi));
  return static_cast<std::uint32_t>(static_cast<T>(r));
}
}  // namespace

std::optional<double> decode_sensor(const CanSensorFormat& fmt, const CanFrame& f) noexcept {
  if (f.rtr() || f.extended() || f.can_id() != fmt.id) return {};
  const std::uint8_t n = fmt.field_size();
  if (f.len < fmt.byte + n) return {};
  const std::uint32_t u = read_raw(&f.data[fmt.byte], n, fmt.big_endian);
  double raw = 0.0;
  switch (fmt.type) {
    case CanSensorFormat::Type::i8:
      raw = static_cast<std::int8_t>(u);
      break;
    case CanSensorFormat::Type::u8:
      raw = static_cast<std::uint8_t>(u);
      break;
    case CanSensorFormat::Type::i16:
      raw = static_cast<std::int16_t>(u);
      break;
    case CanSensorFormat::Type::u16:
      raw = static_cast<std::uint16_t>(u);
      break;
    case CanSensorFormat::Type::i32:
      raw = static_cast<std::int32_t>(u);
      break;
    case CanSensorFormat::Type::u32:
      raw = u;
      break;
    case CanSensorFormat::Type::f32: {
      float x = 0.0F;
      std::memcpy(&x, &u, sizeof x);
      raw = x;
      break;
    }
  }
  return fmt.sign * (raw * fmt.scale + fmt.offset);
}

CanFrame encode_sensor(const CanSensorFormat& fmt, double value_SI) noexcept {
  CanFrame f = CanFrame::classic(fmt.id, fmt.length);
  const double raw = (value_SI / fmt.sign - fmt.offset) / fmt.scale;
  std::uint32_t u = 0;
  switch (fmt.type) {
    case CanSensorFormat::Type::i8:
      u = saturate<std::int8_t>(raw) & 0xFF;
      break;
    case CanSensorFormat::Type::u8:
      u = saturate<std::uint8_t>(raw);
      break;
    case CanSensorFormat::Type::i16:
      u = saturate<std::int16_t>(raw) & 0xFFFF;
      break;
    case CanSensorFormat::Type::u16:
      u = saturate<std::uint16_t>(raw);
      break;
    case CanSensorFormat::Type::i32:
      u = saturate<std::int32_t>(raw);
      break;
    case CanSensorFormat::Type::u32:
      u = saturate<std::uint32_t>(raw);
      break;
    case CanSensorFormat::Type::f32: {
      const auto x = static_cast<float>(raw);
      std::memcpy(&u, &x, sizeof u);
      break;
    }
  }
  write_raw(&f.data[fmt.byte], fmt.field_size(), fmt.big_endian, u);
  return f;
}

}  // namespace jointrig
