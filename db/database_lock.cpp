#include "db/database_lock.hpp"

#include <fcntl.h>
#include <sys/file.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <stdexcept>

namespace jointrig::db {

namespace {

std::string system_error(const std::string& what, int error) {
  return what + ": " + std::strerror(error);
}

// The PID the holder wrote, or "unknown" (a holder between its flock and its write).
std::string holder_pid(int fd) {
  char buf[32] = {};
  const ssize_t n = ::pread(fd, buf, sizeof buf - 1, 0);
  std::string pid(buf, n > 0 ? static_cast<std::size_t>(n) : 0);
  while (!pid.empty() && (pid.back() == '\n' || pid.back() == ' ')) pid.pop_back();
  return pid.empty() ? "unknown" : pid;
}

}  // namespace

DatabaseLock::DatabaseLock(const std::string& database_path) {
  if (database_path == ":memory:") return;
  path_ = database_path + ".lock";
  fd_ = ::open(path_.c_str(), O_RDWR | O_CREAT | O_CLOEXEC, 0644);
  if (fd_ < 0) throw std::runtime_error(system_error("cannot open the lock file " + path_, errno));
  if (::flock(fd_, LOCK_EX | LOCK_NB) != 0) {
    const int error = errno;
    const std::string message =
        error == EWOULDBLOCK
            ? "database " + database_path + " is in use by another jointrigd (PID " +
                  holder_pid(fd_) + ", lock file " + path_ + "); stop it first"
            : system_error("cannot lock " + path_, error);
    ::close(fd_);
    fd_ = -1;
    throw std::runtime_error(message);
  }
  const std::string pid = std::to_string(::getpid()) + "\n";
  if (::ftruncate(fd_, 0) != 0 ||
      ::pwrite(fd_, pid.data(), pid.size(), 0) != static_cast<ssize_t>(pid.size())) {
    const int error = errno;
    ::close(fd_);
    fd_ = -1;
    throw std::runtime_error(system_error("cannot write the PID to " + path_, error));
  }
}

DatabaseLock::~DatabaseLock() {
  if (fd_ >= 0) ::close(fd_);
}

}  // namespace jointrig::db
