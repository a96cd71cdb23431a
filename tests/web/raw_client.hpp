#pragma once
// Test helpers below the HTTP client of tests/support: bytes on a raw loopback socket (malformed
// requests, a header without its body, idle connections), and a capture of spdlog's lines.

#include <arpa/inet.h>
#include <netinet/in.h>
#include <spdlog/sinks/ringbuffer_sink.h>
#include <spdlog/spdlog.h>
#include <sys/socket.h>
#include <sys/time.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <memory>
#include <stdexcept>
#include <string>

namespace jointrig::test {

/// A connected loopback TCP socket; closed on destruction.
class RawConnection {
 public:
  explicit RawConnection(unsigned short port, int fd = -1)
      : fd_(fd < 0 ? ::socket(AF_INET, SOCK_STREAM, 0) : fd) {
    if (fd_ < 0) throw std::runtime_error("socket() failed");
    sockaddr_in a{};
    a.sin_family = AF_INET;
    a.sin_port = htons(port);
    a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
    if (::connect(fd_, reinterpret_cast<sockaddr*>(&a), sizeof a) != 0) {
      ::close(fd_);
      throw std::runtime_error("connect() failed");
    }
  }
  ~RawConnection() { ::close(fd_); }
  RawConnection(const RawConnection&) = delete;
  RawConnection& operator=(const RawConnection&) = delete;

  void send(const std::string& bytes) const {
    std::size_t done = 0;
    while (done < bytes.size()) {
      const ssize_t n = ::send(fd_, bytes.data() + done, bytes.size() - done, MSG_NOSIGNAL);
      if (n <= 0) return;  // the server closed: what it answered is still readable
      done += static_cast<std::size_t>(n);
    }
  }
  /// What arrives until the server closes, or until nothing came for `quiet`.
  [[nodiscard]] std::string receive(
      std::chrono::milliseconds quiet = std::chrono::seconds(5)) const {
    timeval tv{};
    tv.tv_sec = static_cast<time_t>(quiet.count() / 1000);
    tv.tv_usec = static_cast<suseconds_t>((quiet.count() % 1000) * 1000);
    ::setsockopt(fd_, SOL_SOCKET, SO_RCVTIMEO, &tv, sizeof tv);
    std::string out;
    char buf[4096];
    for (;;) {
      const ssize_t n = ::recv(fd_, buf, sizeof buf, 0);
      if (n <= 0) return out;
      out.append(buf, static_cast<std::size_t>(n));
      // One complete answer is enough when the server keeps the connection open.
      const auto end = out.find("\r\n\r\n");
      if (end != std::string::npos) {
        if (out.rfind("HTTP/1.1 1", 0) == 0) return out;  // an interim answer has no body
        const auto cl = out.find("Content-Length: ");
        if (cl != std::string::npos && cl < end) {
          const std::size_t len = std::stoul(out.substr(cl + 16));
          if (out.size() >= end + 4 + len) return out;
        }
      }
    }
  }
  [[nodiscard]] int fd() const { return fd_; }
  /// One recv() of at most `max` bytes (5 s timeout); empty once the server closed.
  [[nodiscard]] std::string receive_some(std::size_t max) const {
    timeval tv{5, 0};
    ::setsockopt(fd_, SOL_SOCKET, SO_RCVTIMEO, &tv, sizeof tv);
    std::string out(max, '\0');
    const ssize_t n = ::recv(fd_, out.data(), max, 0);
    out.resize(n > 0 ? static_cast<std::size_t>(n) : 0);
    return out;
  }

 private:
  int fd_;
};

/// The status code of a raw HTTP answer, 0 if there is none.
inline unsigned raw_status(const std::string& answer) {
  if (answer.rfind("HTTP/1.", 0) != 0 || answer.size() < 12) return 0;
  return static_cast<unsigned>(std::stoul(answer.substr(9, 3)));
}

/// The body of a raw HTTP answer.
inline std::string raw_body(const std::string& answer) {
  const auto end = answer.find("\r\n\r\n");
  return end == std::string::npos ? std::string() : answer.substr(end + 4);
}

/// Copies spdlog's default logger's lines while it lives.
class LogCapture {
 public:
  LogCapture() : sink_(std::make_shared<spdlog::sinks::ringbuffer_sink_mt>(1024)) {
    spdlog::default_logger()->sinks().push_back(sink_);
  }
  ~LogCapture() {
    auto& sinks = spdlog::default_logger()->sinks();
    sinks.erase(std::remove(sinks.begin(), sinks.end(), sink_), sinks.end());
  }
  LogCapture(const LogCapture&) = delete;
  LogCapture& operator=(const LogCapture&) = delete;

  [[nodiscard]] std::string text() const {
    std::string out;
    for (const auto& line : sink_->last_formatted()) out += line;
    return out;
  }
  /// How many lines contain `part`.
  [[nodiscard]] std::size_t count(const std::string& part) const {
    std::size_t n = 0;
    for (const auto& line : sink_->last_formatted()) n += line.find(part) != std::string::npos;
    return n;
  }

 private:
  std::shared_ptr<spdlog::sinks::ringbuffer_sink_mt> sink_;
};

}  // namespace jointrig::test
