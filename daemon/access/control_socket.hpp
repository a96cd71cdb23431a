#pragma once
// The local control socket: an e-stop that needs no HTTP. jointrigd listens on a Unix stream
// socket (default "<database>.control.sock", mode 0600, removed on exit) with a line protocol:
//
//   estop\n   -> "ok tick=<trip tick>\n" once the loop's tick has latched the trip (a bounded
//                wait), or "error <message>\n"
//   status\n  -> "ok state=<ok|tripped> reason=<reason|none> tick=<tick|none> paused=<bool>\n"
//
// One connection is served at a time, with a short read timeout: the socket is the daemon
// user's own (mode 0600), and an e-stop line is answered in well under a millisecond. The thread
// never touches HTTP, the analysis pool or the store before it answers.

#include <functional>
#include <string>
#include <thread>

namespace jointrig {

class ControlSocket {
 public:
  struct Handlers {
    /// Latches the e-stop and returns the answer line (without '\n').
    std::function<std::string()> estop;
    /// Runs after the e-stop's answer is written (the queue pause, which writes the store).
    std::function<void()> after_estop;
    /// The status line (without '\n').
    std::function<std::string()> status;
  };

  /// Binds and listens on `path`. A socket file left by a dead daemon is replaced; one that a
  /// live process answers on is not: throws std::runtime_error naming the path. Also throws
  /// when the path cannot be bound (naming it and the system's reason).
  ControlSocket(std::string path, Handlers handlers);
  /// Stops the thread, closes the socket and removes its file.
  ~ControlSocket();
  ControlSocket(const ControlSocket&) = delete;
  ControlSocket& operator=(const ControlSocket&) = delete;

  [[nodiscard]] const std::string& path() const { return path_; }

  /// The default path of a database's control socket.
  static std::string default_path(const std::string& database_path) {
    return database_path + ".control.sock";
  }

 private:
  void serve();
  void answer(int fd);

  std::string path_;
  Handlers handlers_;
  int listen_fd_ = -1;
  int stop_fd_ = -1;  // an eventfd: written to stop the thread
  std::thread thread_;
};

/// Sends one command line to the control socket at `path` and returns the answer line (without
/// '\n'). Throws std::runtime_error naming the path when it cannot connect, or when no answer
/// comes within `timeout_ms`.
std::string control_request(const std::string& path, const std::string& command,
                            int timeout_ms = 2000);

}  // namespace jointrig
