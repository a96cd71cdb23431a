#pragma once
// One daemon per database: an exclusive flock(2) on "<database>.lock", a file beside the
// database that holds the holder's PID. Held while the DatabaseLock lives (the kernel releases
// it when the process ends, however it ends, so a killed daemon leaves no stale lock). The
// token CLI opens the store beside a running daemon and takes no lock.

#include <sys/types.h>

#include <string>

namespace jointrig::db {

class DatabaseLock {
 public:
  /// Takes the lock of `database_path` (nothing for ":memory:"). Throws std::runtime_error
  /// naming the lock file and the holder's PID when another process holds it, or naming the
  /// file and the system's reason when it cannot be opened.
  explicit DatabaseLock(const std::string& database_path);
  ~DatabaseLock();
  DatabaseLock(const DatabaseLock&) = delete;
  DatabaseLock& operator=(const DatabaseLock&) = delete;

  [[nodiscard]] const std::string& path() const { return path_; }

 private:
  std::string path_;
  int fd_ = -1;
};

}  // namespace jointrig::db
