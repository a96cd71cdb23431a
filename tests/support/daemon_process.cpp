#include "tests/support/daemon_process.hpp"

#include <fcntl.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <regex>
#include <stdexcept>
#include <thread>

#include "tests/support/files.hpp"

namespace jointrig::test {

DaemonProcess::DaemonProcess(const std::string& binary, const std::filesystem::path& db,
                             const std::vector<std::string>& args)
    : log_(db.string() + ".log") {
  std::vector<std::string> argv_s = {binary, "--db", db.string(), "--http", "127.0.0.1:0"};
  // Without authentication unless the test chooses (--auth tokens).
  if (std::find(args.begin(), args.end(), "--auth") == args.end()) {
    argv_s.insert(argv_s.end(), {"--auth", "none"});
  }
  // Without the dashboard (the tests need no web folder, which has node_modules only after
  // `npm ci`) unless the test gives one.
  if (std::find(args.begin(), args.end(), "--web-dir") == args.end() &&
      std::find(args.begin(), args.end(), "--no-dashboard") == args.end()) {
    argv_s.emplace_back("--no-dashboard");
  }
  argv_s.insert(argv_s.end(), args.begin(), args.end());
  std::filesystem::remove(log_);  // before the fork: the wait below must not read an old log
  pid_ = fork();
  if (pid_ == 0) {
    const int fd = open(log_.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    dup2(fd, 1);
    dup2(fd, 2);
    std::vector<char*> argv;
    argv.reserve(argv_s.size() + 1);
    for (auto& a : argv_s) argv.push_back(a.data());
    argv.push_back(nullptr);
    execv(binary.c_str(), argv.data());
    _exit(127);
  }
  const std::regex listening(R"(listening on https?://127\.0\.0\.1:(\d+)/)");
  for (int i = 0; i < 300; ++i) {
    std::smatch m;
    const std::string text = log();
    if (std::regex_search(text, m, listening)) {
      port_ = static_cast<unsigned short>(std::stoi(m[1]));
      return;
    }
    int status = 0;
    if (waitpid(pid_, &status, WNOHANG) == pid_) {
      pid_ = -1;
      throw std::runtime_error("jointrigd exited at start: " + text);
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  kill();
  throw std::runtime_error("jointrigd did not start listening: " + log());
}

DaemonProcess::~DaemonProcess() {
  if (pid_ > 0) kill();
}

std::string DaemonProcess::log() const {
  return read_file(log_);
}

int DaemonProcess::stop() {
  if (pid_ <= 0) return -1;
  ::kill(pid_, SIGTERM);
  int status = 0;
  waitpid(pid_, &status, 0);
  pid_ = -1;
  return WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
}

void DaemonProcess::kill() {
  if (pid_ <= 0) return;
  ::kill(pid_, SIGKILL);
  int status = 0;
  waitpid(pid_, &status, 0);
  pid_ = -1;
}

}  // namespace jointrig::test
