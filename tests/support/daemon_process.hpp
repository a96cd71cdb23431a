#pragma once
// Starts a real jointrigd for integration tests: a temporary database, a free loopback port
// (read back from the daemon's log), stopped with SIGTERM or killed with SIGKILL.

#include <sys/types.h>

#include <filesystem>
#include <string>
#include <vector>

namespace jointrig::test {

class DaemonProcess {
 public:
  /// Starts `binary` with `args` plus --db, --http 127.0.0.1:0, unless `args` has --auth,
  /// --auth none, and unless it has --web-dir, --no-dashboard; waits until it listens.
  DaemonProcess(const std::string& binary, const std::filesystem::path& db,
                const std::vector<std::string>& args);
  ~DaemonProcess();
  DaemonProcess(const DaemonProcess&) = delete;
  DaemonProcess& operator=(const DaemonProcess&) = delete;

  [[nodiscard]] unsigned short port() const { return port_; }
  [[nodiscard]] pid_t pid() const { return pid_; }
  /// SIGTERM and wait; returns the exit status.
  int stop();
  /// SIGKILL and wait.
  void kill();
  [[nodiscard]] std::string log() const;

 private:
  pid_t pid_ = -1;
  unsigned short port_ = 0;
  std::filesystem::path log_;
};

}  // namespace jointrig::test
