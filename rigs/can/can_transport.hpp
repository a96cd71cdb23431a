#pragma once
// The CAN frame channel: send, receive without blocking, wait until a deadline, and the bus's
// error state. Two transports carry the same bytes (rigs/can/can_frame.hpp):
//
//   SocketCAN   a raw socket (PF_CAN, CAN_RAW) bound to an interface ("can0", "vcan0"), classic
//               or FD frames, kernel receive filters for the configured ids, error frames on
//               (CAN_RAW_ERR_FILTER): bus-off, error-passive and the error counters are reported.
//   SeqPacket   the struct can_frame / canfd_frame bytes over a Unix-domain SOCK_SEQPACKET
//               socket: a socket pair in one process (the in-process emulators of --emulate), or
//               a named socket between two (`jointrig emulate --socket PATH`). The filters are
//               applied here, as the kernel would; a peer may send error frames (CAN_ERR_FLAG)
//               to inject bus-off or error-passive, decoded exactly as on a real bus.
//
// send(), receive(), wait() and the getters are real-time safe: no allocation, lock, log or
// exception; their only system calls are the one send/recv/poll they stand for. Opening,
// filters and the named socket's listen/accept are not (they throw std::runtime_error).

#include <cstdint>
#include <memory>
#include <span>
#include <string>
#include <utility>
#include <vector>

#include "rigs/can/can_frame.hpp"

namespace jointrig {

/// ISO 11898-1 fault confinement, as the controller reports it.
enum class CanBusState : std::uint8_t { error_active, error_warning, error_passive, bus_off };
const char* to_string(CanBusState s) noexcept;

/// Counters since the transport was opened (or reset_counters()).
struct CanCounters {
  std::uint64_t frames_sent = 0;
  std::uint64_t frames_received = 0;  ///< data frames that passed the filters
  std::uint64_t send_failures = 0;    ///< send() returned false (full queue, bus-off, closed)
  std::uint64_t error_frames = 0;     ///< error frames received (CAN_ERR_FLAG)
  std::uint64_t bus_off_events = 0;
  std::uint64_t malformed = 0;        ///< datagrams that were no can_frame/canfd_frame
  std::uint8_t tx_error_counter = 0;  ///< TEC of the last error frame that carried it
  std::uint8_t rx_error_counter = 0;  ///< REC of the last error frame that carried it
};

/// A receive filter as CAN_RAW_FILTER takes it: passes when (id & mask) == (filter.id & mask).
struct CanIdFilter {
  std::uint32_t id = 0;
  std::uint32_t mask = CAN_SFF_MASK;
};

class CanTransport {
 public:
  virtual ~CanTransport() = default;
  /// Sends one frame without blocking; false (and counted) when it cannot: full queue, bus-off,
  /// a closed peer, an FD frame on a classic socket.
  virtual bool send(const CanFrame& frame) noexcept = 0;
  /// The next data frame that passes the filters, without blocking; false when there is none.
  /// Error frames are consumed here (bus state, counters), never returned.
  virtual bool receive(CanFrame& out) noexcept = 0;
  /// Waits until a frame may be received or CLOCK_MONOTONIC reaches deadline_ns; false at the
  /// deadline (or on an error).
  virtual bool wait(std::int64_t deadline_ns) noexcept = 0;
  /// False once the peer has gone (SeqPacket) or the interface went down.
  [[nodiscard]] virtual bool connected() const noexcept = 0;

  [[nodiscard]] CanBusState bus_state() const noexcept { return state_; }
  [[nodiscard]] const CanCounters& counters() const noexcept { return counters_; }
  void reset_counters() noexcept { counters_ = {}; }
  /// Off the tick: only frames passing one of `filters` are received (empty: all).
  virtual void set_filters(std::span<const CanIdFilter> filters) = 0;

 protected:
  /// Decodes an error frame (linux/can/error.h) into the state and the counters.
  void on_error_frame(const CanFrame& f) noexcept;
  CanBusState state_ = CanBusState::error_active;
  CanCounters counters_;
};

/// A transport over one socket descriptor (SocketCAN raw, or a Unix SOCK_SEQPACKET).
class SocketCanTransport final : public CanTransport {
 public:
  enum class Kind : std::uint8_t { socketcan, seqpacket };
  /// Takes ownership of `fd`.
  SocketCanTransport(int fd, Kind kind, bool fd_frames);
  ~SocketCanTransport() override;
  SocketCanTransport(const SocketCanTransport&) = delete;
  SocketCanTransport& operator=(const SocketCanTransport&) = delete;

  bool send(const CanFrame& frame) noexcept override;
  bool receive(CanFrame& out) noexcept override;
  bool wait(std::int64_t deadline_ns) noexcept override;
  [[nodiscard]] bool connected() const noexcept override { return connected_; }
  void set_filters(std::span<const CanIdFilter> filters) override;
  [[nodiscard]] Kind kind() const noexcept { return kind_; }
  [[nodiscard]] int native_handle() const noexcept { return fd_; }

 private:
  [[nodiscard]] bool passes(std::uint32_t id) const noexcept;
  int fd_;
  Kind kind_;
  bool fd_frames_;
  bool connected_ = true;
  std::vector<CanIdFilter> filters_;  // SeqPacket only (the kernel filters SocketCAN)
};

/// Whether this kernel has PF_CAN (a CAN_RAW socket can be created).
bool socketcan_available() noexcept;

/// Opens a raw SocketCAN socket on `interface`, with FD frames when `fd`, error frames on.
/// Throws std::runtime_error naming the interface.
std::unique_ptr<SocketCanTransport> open_socketcan(const std::string& interface, bool fd);

/// Two connected SeqPacket transports (the rig's end, the devices' end).
std::pair<std::unique_ptr<SocketCanTransport>, std::unique_ptr<SocketCanTransport>> seqpacket_pair(
    bool fd);

/// The listening end of a named SeqPacket socket at `path` (replaces a stale socket file).
class SeqPacketListener {
 public:
  explicit SeqPacketListener(const std::string& path);
  ~SeqPacketListener();
  SeqPacketListener(const SeqPacketListener&) = delete;
  SeqPacketListener& operator=(const SeqPacketListener&) = delete;
  /// Waits up to timeout_s for one peer; null on timeout.
  std::unique_ptr<SocketCanTransport> accept(double timeout_s, bool fd);
  [[nodiscard]] const std::string& path() const { return path_; }

 private:
  int fd_;
  std::string path_;
};

/// Connects to the named SeqPacket socket at `path`, retrying for up to timeout_s.
std::unique_ptr<SocketCanTransport> connect_seqpacket(const std::string& path, bool fd,
                                                      double timeout_s);

/// CLOCK_MONOTONIC now [ns].
std::int64_t monotonic_ns() noexcept;

}  // namespace jointrig
