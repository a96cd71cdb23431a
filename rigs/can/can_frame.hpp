#pragma once
// One CAN frame as the rest of the CAN code sees it, and its wire form: the very bytes of Linux's
// `struct can_frame` (classic, 16 bytes, CAN_MTU) and `struct canfd_frame` (FD, 72 bytes,
// CANFD_MTU), which both transports carry (rigs/can/can_transport.hpp). The identifier keeps
// SocketCAN's flag bits (CAN_EFF_FLAG, CAN_RTR_FLAG, CAN_ERR_FLAG), so that an error frame is
// the same thing on a real bus and on the socket pair.

#include <linux/can.h>

#include <array>
#include <cstddef>
#include <cstdint>
#include <cstring>

namespace jointrig {

struct CanFrame {
  std::uint32_t id = 0;       ///< 11- or 29-bit identifier with SocketCAN's flag bits
  std::uint8_t len = 0;       ///< payload bytes (0..8 classic, 0..64 FD)
  bool fd = false;            ///< a CAN FD frame (canfd_frame on the wire)
  std::uint8_t fd_flags = 0;  ///< CANFD_BRS, CANFD_ESI (FD only)
  std::array<std::uint8_t, CANFD_MAX_DLEN> data{};

  [[nodiscard]] std::uint32_t can_id() const noexcept {
    return id & ((id & CAN_EFF_FLAG) != 0 ? CAN_EFF_MASK : CAN_SFF_MASK);
  }
  [[nodiscard]] bool rtr() const noexcept { return (id & CAN_RTR_FLAG) != 0; }
  [[nodiscard]] bool error() const noexcept { return (id & CAN_ERR_FLAG) != 0; }
  [[nodiscard]] bool extended() const noexcept { return (id & CAN_EFF_FLAG) != 0; }

  /// A classic data frame with an 11-bit id.
  static CanFrame classic(std::uint32_t id11, std::uint8_t len) noexcept {
    CanFrame f;
    f.id = id11 & CAN_SFF_MASK;
    f.len = len;
    return f;
  }
  /// A remote request (RTR) for `len` bytes at an 11-bit id.
  static CanFrame remote(std::uint32_t id11, std::uint8_t len) noexcept {
    CanFrame f = classic(id11, len);
    f.id |= CAN_RTR_FLAG;
    return f;
  }
};

/// Serialises `f` as a struct can_frame (classic) or canfd_frame (fd) into `out`; returns the
/// size written (CAN_MTU or CANFD_MTU).
inline std::size_t to_wire(const CanFrame& f, std::array<std::uint8_t, CANFD_MTU>& out) noexcept {
  out.fill(0);
  if (f.fd) {
    canfd_frame w{};
    w.can_id = f.id;
    w.len = f.len > CANFD_MAX_DLEN ? CANFD_MAX_DLEN : f.len;
    w.flags = f.fd_flags;
    std::memcpy(w.data, f.data.data(), w.len);
    std::memcpy(out.data(), &w, sizeof w);
    return CANFD_MTU;
  }
  can_frame w{};
  w.can_id = f.id;
  w.len = f.len > CAN_MAX_DLEN ? CAN_MAX_DLEN : f.len;
  std::memcpy(w.data, f.data.data(), w.len);
  std::memcpy(out.data(), &w, sizeof w);
  return CAN_MTU;
}

/// Parses the bytes of a struct can_frame (n == CAN_MTU) or canfd_frame (n == CANFD_MTU);
/// false for any other size or a length beyond the frame's maximum.
inline bool from_wire(const std::uint8_t* bytes, std::size_t n, CanFrame& out) noexcept {
  if (n == CAN_MTU) {
    can_frame w{};
    std::memcpy(&w, bytes, sizeof w);
    if (w.len > CAN_MAX_DLEN) return false;
    out.id = w.can_id;
    out.len = w.len;
    out.fd = false;
    out.fd_flags = 0;
    std::memcpy(out.data.data(), w.data, CAN_MAX_DLEN);
    return true;
  }
  if (n == CANFD_MTU) {
    canfd_frame w{};
    std::memcpy(&w, bytes, sizeof w);
    if (w.len > CANFD_MAX_DLEN) return false;
    out.id = w.can_id;
    out.len = w.len;
    out.fd = true;
    out.fd_flags = w.flags;
    std::memcpy(out.data.data(), w.data, CANFD_MAX_DLEN);
    return true;
  }
  return false;
}

// Little- and big-endian field access for the codecs.
inline void put_u16le(std::uint8_t* p, std::uint16_t v) noexcept {
  p[0] = static_cast<std::uint8_t>(v);
  p[1] = static_cast<std::uint8_t>(v >> 8);
}
inline void put_u32le(std::uint8_t* p, std::uint32_t v) noexcept {
  for (int i = 0; i < 4; ++i) p[i] = static_cast<std::uint8_t>(v >> (8 * i));
}
inline std::uint16_t get_u16le(const std::uint8_t* p) noexcept {
  return static_cast<std::uint16_t>(p[0] | (p[1] << 8));
}
inline std::uint32_t get_u32le(const std::uint8_t* p) noexcept {
  return static_cast<std::uint32_t>(p[0]) | (static_cast<std::uint32_t>(p[1]) << 8) |
         (static_cast<std::uint32_t>(p[2]) << 16) | (static_cast<std::uint32_t>(p[3]) << 24);
}
inline void put_f32le(std::uint8_t* p, float v) noexcept {
  std::uint32_t u = 0;
  std::memcpy(&u, &v, sizeof u);
  put_u32le(p, u);
}
inline float get_f32le(const std::uint8_t* p) noexcept {
  const std::uint32_t u = get_u32le(p);
  float v = 0.0F;
  std::memcpy(&v, &u, sizeof v);
  return v;
}

}  // namespace jointrig
