#include "daemon/access/control_socket.hpp"

#include <poll.h>
#include <pthread.h>
#include <sched.h>
#include <spdlog/spdlog.h>
#include <sys/eventfd.h>
#include <sys/resource.h>
#include <sys/socket.h>
#include <sys/stat.h>
#include <sys/syscall.h>
#include <sys/un.h>
#include <unistd.h>

#include <cerrno>
#include <chrono>
#include <cstring>
#include <optional>
#include <stdexcept>
#include <utility>

namespace jointrig {

namespace {

constexpr int kReadTimeoutMs = 500;  // a client that connects and says nothing
constexpr std::size_t kMaxLine = 64;

std::string system_error(const std::string& what, const std::string& path) {
  return "control socket " + path + ": " + what + ": " + std::strerror(errno);
}

sockaddr_un address_of(const std::string& path) {
  sockaddr_un a{};
  a.sun_family = AF_UNIX;
  if (path.empty() || path.size() >= sizeof a.sun_path) {
    throw std::runtime_error("control socket " + path + ": the path must be 1.." +
                             std::to_string(sizeof a.sun_path - 1) + " bytes long");
  }
  std::memcpy(a.sun_path, path.c_str(), path.size() + 1);
  return a;
}

class Fd {
 public:
  explicit Fd(int fd) : fd_(fd) {}
  ~Fd() {
    if (fd_ >= 0) ::close(fd_);
  }
  Fd(const Fd&) = delete;
  Fd& operator=(const Fd&) = delete;
  [[nodiscard]] int get() const { return fd_; }
  int release() { return std::exchange(fd_, -1); }

 private:
  int fd_;
};

// Waits for `fd` to be readable; false on timeout.
bool readable(int fd, int timeout_ms) {
  pollfd p{fd, POLLIN, 0};
  for (;;) {
    const int n = ::poll(&p, 1, timeout_ms);
    if (n >= 0) return n > 0;
    if (errno != EINTR) return false;
  }
}

// Reads one line (without '\n') within `timeout_ms`; nullopt on timeout, EOF first or overlong.
std::optional<std::string> read_line(int fd, int timeout_ms) {
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::milliseconds(timeout_ms);
  std::string line;
  char buf[kMaxLine];
  while (line.size() <= kMaxLine) {
    const auto left = std::chrono::duration_cast<std::chrono::milliseconds>(
        deadline - std::chrono::steady_clock::now());
    if (left.count() <= 0 || !readable(fd, static_cast<int>(left.count()))) return std::nullopt;
    const ssize_t n = ::recv(fd, buf, sizeof buf, 0);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) return std::nullopt;
    line.append(buf, static_cast<std::size_t>(n));
    if (const auto nl = line.find('\n'); nl != std::string::npos) return line.substr(0, nl);
  }
  return std::nullopt;
}

void write_all(int fd, const std::string& text) {
  std::size_t done = 0;
  while (done < text.size()) {
    const ssize_t n = ::send(fd, text.data() + done, text.size() - done, MSG_NOSIGNAL);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) return;  // the client went away
    done += static_cast<std::size_t>(n);
  }
}

}  // namespace

ControlSocket::ControlSocket(std::string path, Handlers handlers)
    : path_(std::move(path)), handlers_(std::move(handlers)) {
  const sockaddr_un a = address_of(path_);
  Fd fd(::socket(AF_UNIX, SOCK_STREAM | SOCK_CLOEXEC, 0));
  if (fd.get() < 0) throw std::runtime_error(system_error("socket()", path_));
  if (::bind(fd.get(), reinterpret_cast<const sockaddr*>(&a), sizeof a) != 0) {
    if (errno != EADDRINUSE) throw std::runtime_error(system_error("cannot bind", path_));
    // A file is there: a live daemon's socket, or one that a dead daemon left.
    const Fd probe(::socket(AF_UNIX, SOCK_STREAM | SOCK_CLOEXEC, 0));
    if (::connect(probe.get(), reinterpret_cast<const sockaddr*>(&a), sizeof a) == 0) {
      throw std::runtime_error("control socket " + path_ +
                               ": another live daemon listens on it; stop it first (or give "
                               "this one its own --control-socket)");
    }
    if (errno != ECONNREFUSED) {
      throw std::runtime_error(system_error("exists and cannot be probed", path_));
    }
    spdlog::warn("control socket {}: replacing the socket file a stopped daemon left", path_);
    if (::unlink(path_.c_str()) != 0 ||
        ::bind(fd.get(), reinterpret_cast<const sockaddr*>(&a), sizeof a) != 0) {
      throw std::runtime_error(system_error("cannot bind", path_));
    }
  }
  // Nobody can connect before listen(): the mode is set first.
  if (::chmod(path_.c_str(), S_IRUSR | S_IWUSR) != 0) {
    const std::string why = system_error("cannot set mode 0600", path_);
    ::unlink(path_.c_str());
    throw std::runtime_error(why);
  }
  if (::listen(fd.get(), 16) != 0) {
    const std::string why = system_error("cannot listen", path_);
    ::unlink(path_.c_str());
    throw std::runtime_error(why);
  }
  stop_fd_ = ::eventfd(0, EFD_CLOEXEC);
  if (stop_fd_ < 0) {
    const std::string why = system_error("eventfd()", path_);
    ::unlink(path_.c_str());
    throw std::runtime_error(why);
  }
  listen_fd_ = fd.release();
  thread_ = std::thread([this] { serve(); });
}

ControlSocket::~ControlSocket() {
  const std::uint64_t one = 1;
  if (::write(stop_fd_, &one, sizeof one) != sizeof one) {
    spdlog::error("control socket {}: cannot stop its thread", path_);
  }
  if (thread_.joinable()) thread_.join();
  ::close(listen_fd_);
  ::close(stop_fd_);
  ::unlink(path_.c_str());
}

void ControlSocket::serve() {
  // The local e-stop's thread stands above every normal thread for the CPU where that is
  // permitted: SCHED_FIFO 1 (below any loop priority, 1..99; it sleeps in poll() and in the
  // e-stop's wait for the tick), else nice -10, else it runs at normal priority.
  ::pthread_setname_np(::pthread_self(), "control-socket");
  const sched_param fifo{1};
  if (::pthread_setschedparam(::pthread_self(), SCHED_FIFO, &fifo) != 0 &&
      ::setpriority(PRIO_PROCESS, static_cast<id_t>(::syscall(SYS_gettid)), -10) != 0) {
    spdlog::warn(
        "control socket {}: its thread runs at normal priority (SCHED_FIFO 1 or nice -10 need "
        "CAP_SYS_NICE, an rtprio or a nice limit: {})",
        path_, std::strerror(errno));
  }
  for (;;) {
    pollfd p[2] = {{listen_fd_, POLLIN, 0}, {stop_fd_, POLLIN, 0}};
    if (::poll(p, 2, -1) < 0) {
      if (errno == EINTR) continue;
      spdlog::error("{}", system_error("poll()", path_));
      return;
    }
    if ((p[1].revents & POLLIN) != 0) return;
    if ((p[0].revents & POLLIN) == 0) continue;
    const Fd client(::accept4(listen_fd_, nullptr, nullptr, SOCK_CLOEXEC));
    if (client.get() < 0) {
      if (errno == EMFILE || errno == ENFILE) {
        // Wait for a descriptor rather than spin; the stop still ends the wait.
        pollfd s{stop_fd_, POLLIN, 0};
        if (::poll(&s, 1, 100) > 0) return;
      }
      continue;
    }
    try {
      answer(client.get());
    } catch (const std::exception& e) {
      spdlog::error("control socket {}: {}", path_, e.what());
      write_all(client.get(), std::string("error ") + e.what() + "\n");
    }
  }
}

void ControlSocket::answer(int fd) {
  const auto line = read_line(fd, kReadTimeoutMs);
  if (!line) {
    write_all(fd, "error expected one command line (estop or status) within " +
                      std::to_string(kReadTimeoutMs) + " ms\n");
    return;
  }
  std::string command = *line;
  if (!command.empty() && command.back() == '\r') command.pop_back();
  if (command == "estop") {
    const std::string reply = handlers_.estop();
    write_all(fd, reply + "\n");
    spdlog::warn("control socket: e-stop: {}", reply);
    if (handlers_.after_estop) handlers_.after_estop();
  } else if (command == "status") {
    write_all(fd, handlers_.status() + "\n");
  } else {
    std::string shown;
    for (const char c : command) shown += (c >= 0x20 && c < 0x7f) ? c : '?';
    write_all(fd, "error unknown command '" + shown + "' (known: estop, status)\n");
  }
}

std::string control_request(const std::string& path, const std::string& command, int timeout_ms) {
  const sockaddr_un a = address_of(path);
  const Fd fd(::socket(AF_UNIX, SOCK_STREAM | SOCK_CLOEXEC, 0));
  if (fd.get() < 0) throw std::runtime_error(system_error("socket()", path));
  if (::connect(fd.get(), reinterpret_cast<const sockaddr*>(&a), sizeof a) != 0) {
    throw std::runtime_error(system_error("cannot connect", path));
  }
  write_all(fd.get(), command + "\n");
  const auto line = read_line(fd.get(), timeout_ms);
  if (!line) {
    throw std::runtime_error("control socket " + path + ": no answer within " +
                             std::to_string(timeout_ms) + " ms");
  }
  return *line;
}

}  // namespace jointrig
