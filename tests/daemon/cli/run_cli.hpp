#pragma once
// Runs the project's executables as a user would; stdout captured.

#include <sys/wait.h>

#include <array>
#include <cstdio>
#include <string>

namespace jointrig::test {

struct CliResult {
  int status;
  std::string out;
};

/// Runs `command` in the shell; its stdout captured (stderr goes where the command sends it).
inline CliResult run_command(const std::string& command) {
  FILE* p = popen(command.c_str(), "r");
  std::string out;
  std::array<char, 4096> buf{};
  while (std::fgets(buf.data(), buf.size(), p) != nullptr) out += buf.data();
  const int rc = pclose(p);
  return {WEXITSTATUS(rc), out};
}

/// Runs the jointrig executable (JOINTRIG_CLI_PATH) with `args`; stderr discarded.
inline CliResult run_cli(const std::string& args) {
  return run_command(std::string(JOINTRIG_CLI_PATH) + " " + args + " 2>/dev/null");
}

}  // namespace jointrig::test
