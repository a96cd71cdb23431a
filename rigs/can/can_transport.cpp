#include "rigs/can/can_transport.hpp"

#include <fcntl.h>
#include <linux/can/error.h>
#include <linux/can/raw.h>
#include <net/if.h>
#include <poll.h>
#include <sys/socket.h>
#include <sys/un.h>
#include <unistd.h>

#include <cerrno>
#include <chrono>
#include <cstring>
#include <ctime>
#include <stdexcept>
#include <thread>

namespace jointrig {

const char* to_string(CanBusState s) noexcept {
  switch (s) {
    case CanBusState::error_active:
      return "error_active";
    case CanBusState::error_warning:
      return "error_warning";
    case CanBusState::error_passive:
      return "error_passive";
    case CanBusState::bus_off:
      return "bus_off";
  }
  return "?";
}

std::int64_t monotonic_ns() noexcept {
  timespec ts{};
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return static_cast<std::int64_t>(ts.tv_sec) * 1'000'000'000 + ts.tv_nsec;
}

void CanTransport::on_error_frame(const CanFrame& f) noexcept {
  ++counters_.error_frames;
  const std::uint32_t cls = f.id & CAN_ERR_MASK;
  if ((cls & CAN_ERR_CNT) != 0 && f.len >= 8) {
    counters_.tx_error_counter = f.data[6];
    counters_.rx_error_counter = f.data[7];
  }
  if ((cls & CAN_ERR_BUSOFF) != 0) {
    if (state_ != CanBusState::bus_off) ++counters_.bus_off_events;
    state_ = CanBusState::bus_off;
    return;
  }
  if ((cls & CAN_ERR_RESTARTED) != 0) {
    state_ = CanBusState::error_active;
    return;
  }
  if ((cls & CAN_ERR_CRTL) != 0 && f.len >= 2) {
    const std::uint8_t c = f.data[1];
    if ((c & (CAN_ERR_CRTL_RX_PASSIVE | CAN_ERR_CRTL_TX_PASSIVE)) != 0) {
      state_ = CanBusState::error_passive;
    } else if ((c & (CAN_ERR_CRTL_RX_WARNING | CAN_ERR_CRTL_TX_WARNING)) != 0) {
      state_ = CanBusState::error_warning;
    } else if ((c & CAN_ERR_CRTL_ACTIVE) != 0) {
      state_ = CanBusState::error_active;
    }
  }
}

SocketCanTransport::SocketCanTransport(int fd, Kind kind, bool fd_frames)
    : fd_(fd), kind_(kind), fd_frames_(fd_frames) {}

SocketCanTransport::~SocketCanTransport() {
  if (fd_ >= 0) ::close(fd_);
}

bool SocketCanTransport::passes(std::uint32_t id) const noexcept {
  if (filters_.empty()) return true;
  for (const auto& f : filters_) {
    if ((id & f.mask) == (f.id & f.mask)) return true;
  }
  return false;
}

bool SocketCanTransport::send(const CanFrame& frame) noexcept {
  if (state_ == CanBusState::bus_off || !connected_ || (frame.fd && !fd_frames_)) {
    ++counters_.send_failures;
    return false;
  }
  std::array<std::uint8_t, CANFD_MTU> wire{};
  const std::size_t n = to_wire(frame, wire);
  const ssize_t r = ::send(fd_, wire.data(), n, MSG_DONTWAIT | MSG_NOSIGNAL);
  if (r != static_cast<ssize_t>(n)) {
    if (r < 0 && (errno == EPIPE || errno == ECONNRESET || errno == ENOTCONN)) connected_ = false;
    if (r < 0 && errno == ENETDOWN) state_ = CanBusState::bus_off;
    ++counters_.send_failures;
    return false;
  }
  ++counters_.frames_sent;
  return true;
}

bool SocketCanTransport::receive(CanFrame& out) noexcept {
  for (;;) {
    std::array<std::uint8_t, CANFD_MTU> wire{};
    const ssize_t r = ::recv(fd_, wire.data(), wire.size(), MSG_DONTWAIT);
    if (r == 0 && kind_ == Kind::seqpacket) {
      connected_ = false;
      return false;
    }
    if (r < 0) {
      if (errno == ECONNRESET || errno == ENOTCONN) connected_ = false;
      if (errno == ENETDOWN) state_ = CanBusState::bus_off;
      return false;
    }
    CanFrame f;
    if (!from_wire(wire.data(), static_cast<std::size_t>(r), f)) {
      ++counters_.malformed;
      continue;
    }
    if (f.error()) {
      on_error_frame(f);
      continue;
    }
    if (kind_ == Kind::seqpacket && !passes(f.id)) continue;
    // Frames that arrive while the controller is bus-off cannot have come over the bus: a
    // controller that receives again has recovered (the kernel's restart also says so).
    ++counters_.frames_received;
    out = f;
    return true;
  }
}

bool SocketCanTransport::wait(std::int64_t deadline_ns) noexcept {
  for (;;) {
    const std::int64_t left_ns = deadline_ns - monotonic_ns();
    if (left_ns <= 0) return false;
    pollfd p{fd_, POLLIN, 0};
    timespec ts{static_cast<time_t>(left_ns / 1'000'000'000),
                static_cast<long>(left_ns % 1'000'000'000)};
    const int r = ::ppoll(&p, 1, &ts, nullptr);
    if (r > 0) return true;
    if (r == 0) return false;
    if (errno != EINTR) return false;
  }
}

void SocketCanTransport::set_filters(std::span<const CanIdFilter> filters) {
  filters_.assign(filters.begin(), filters.end());
  if (kind_ != Kind::socketcan) return;
  std::vector<can_filter> k;
  for (const auto& f : filters) k.push_back(can_filter{f.id, f.mask});
  if (::setsockopt(fd_, SOL_CAN_RAW, CAN_RAW_FILTER, k.empty() ? nullptr : k.data(),
                   static_cast<socklen_t>(k.size() * sizeof(can_filter))) != 0) {
    throw std::runtime_error(std::string("can: CAN_RAW_FILTER: ") + std::strerror(errno));
  }
}

bool socketcan_available() noexcept {
  const int fd = ::socket(PF_CAN, SOCK_RAW, CAN_RAW);
  if (fd < 0) return false;
  ::close(fd);
  return true;
}

std::unique_ptr<SocketCanTransport> open_socketcan(const std::string& interface, bool fd) {
  const int s = ::socket(PF_CAN, SOCK_RAW | SOCK_CLOEXEC, CAN_RAW);
  if (s < 0) {
    throw std::runtime_error("can.interface: cannot open a CAN_RAW socket (" +
                             std::string(std::strerror(errno)) +
                             "): is the kernel's can-raw module loaded?");
  }
  auto t = std::make_unique<SocketCanTransport>(s, SocketCanTransport::Kind::socketcan, fd);
  if (interface.size() >= IFNAMSIZ) {
    throw std::runtime_error("can.interface: '" + interface + "' is longer than IFNAMSIZ");
  }
  const unsigned index = if_nametoindex(interface.c_str());
  if (index == 0) {
    throw std::runtime_error("can.interface: no network interface '" + interface +
                             "' (ip link show; ip link set " + interface +
                             " up type can bitrate ...)");
  }
  if (fd) {
    const int on = 1;
    if (::setsockopt(s, SOL_CAN_RAW, CAN_RAW_FD_FRAMES, &on, sizeof on) != 0) {
      throw std::runtime_error("can.fd: interface '" + interface +
                               "' refuses CAN FD frames: " + std::strerror(errno));
    }
  }
  const can_err_mask_t err_mask = CAN_ERR_TX_TIMEOUT | CAN_ERR_CRTL | CAN_ERR_BUSOFF |
                                  CAN_ERR_BUSERROR | CAN_ERR_RESTARTED | CAN_ERR_CNT;
  if (::setsockopt(s, SOL_CAN_RAW, CAN_RAW_ERR_FILTER, &err_mask, sizeof err_mask) != 0) {
    throw std::runtime_error(std::string("can: CAN_RAW_ERR_FILTER: ") + std::strerror(errno));
  }
  sockaddr_can addr{};
  addr.can_family = AF_CAN;
  addr.can_ifindex = static_cast<int>(index);
  if (::bind(s, reinterpret_cast<sockaddr*>(&addr), sizeof addr) != 0) {
    throw std::runtime_error("can.interface: cannot bind to '" + interface +
                             "': " + std::strerror(errno));
  }
  return t;
}

std::pair<std::unique_ptr<SocketCanTransport>, std::unique_ptr<SocketCanTransport>> seqpacket_pair(
    bool fd) {
  int sv[2] = {-1, -1};
  if (::socketpair(AF_UNIX, SOCK_SEQPACKET | SOCK_CLOEXEC, 0, sv) != 0) {
    throw std::runtime_error(std::string("can: socketpair(SOCK_SEQPACKET): ") +
                             std::strerror(errno));
  }
  using K = SocketCanTransport::Kind;
  return {std::make_unique<SocketCanTransport>(sv[0], K::seqpacket, fd),
          std::make_unique<SocketCanTransport>(sv[1], K::seqpacket, fd)};
}

namespace {
sockaddr_un unix_address(const std::string& path) {
  sockaddr_un a{};
  a.sun_family = AF_UNIX;
  if (path.empty() || path.size() >= sizeof a.sun_path) {
    throw std::runtime_error("--socket: '" + path + "' is empty or longer than " +
                             std::to_string(sizeof a.sun_path - 1) + " characters");
  }
  std::memcpy(a.sun_path, path.c_str(), path.size() + 1);
  return a;
}
}  // namespace

SeqPacketListener::SeqPacketListener(const std::string& path) : fd_(-1), path_(path) {
  const sockaddr_un a = unix_address(path);
  fd_ = ::socket(AF_UNIX, SOCK_SEQPACKET | SOCK_CLOEXEC, 0);
  if (fd_ < 0) throw std::runtime_error(std::string("--socket: socket: ") + std::strerror(errno));
  ::unlink(path.c_str());
  if (::bind(fd_, reinterpret_cast<const sockaddr*>(&a), sizeof a) != 0 || ::listen(fd_, 1) != 0) {
    const std::string why = std::strerror(errno);
    ::close(fd_);
    throw std::runtime_error("--socket: cannot listen at '" + path + "': " + why);
  }
}

SeqPacketListener::~SeqPacketListener() {
  if (fd_ >= 0) ::close(fd_);
  ::unlink(path_.c_str());
}

std::unique_ptr<SocketCanTransport> SeqPacketListener::accept(double timeout_s, bool fd) {
  pollfd p{fd_, POLLIN, 0};
  if (::poll(&p, 1, static_cast<int>(timeout_s * 1000.0)) <= 0) return nullptr;
  const int c = ::accept4(fd_, nullptr, nullptr, SOCK_CLOEXEC);
  if (c < 0) return nullptr;
  return std::make_unique<SocketCanTransport>(c, SocketCanTransport::Kind::seqpacket, fd);
}

std::unique_ptr<SocketCanTransport> connect_seqpacket(const std::string& path, bool fd,
                                                      double timeout_s) {
  const sockaddr_un a = unix_address(path);
  const auto until = std::chrono::steady_clock::now() + std::chrono::duration<double>(timeout_s);
  for (;;) {
    const int s = ::socket(AF_UNIX, SOCK_SEQPACKET | SOCK_CLOEXEC, 0);
    if (s < 0) throw std::runtime_error(std::string("can: socket: ") + std::strerror(errno));
    if (::connect(s, reinterpret_cast<const sockaddr*>(&a), sizeof a) == 0) {
      return std::make_unique<SocketCanTransport>(s, SocketCanTransport::Kind::seqpacket, fd);
    }
    const std::string why = std::strerror(errno);
    ::close(s);
    if (std::chrono::steady_clock::now() >= until) {
      std::string msg = "can.socket: cannot connect to '";
      msg += path;
      msg += "': ";
      msg += why;
      throw std::runtime_error(msg);
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
}

}  // namespace jointrig
