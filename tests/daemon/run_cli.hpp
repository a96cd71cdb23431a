#pragma once
// Runs the jointrig executable (JOINTRIG_CLI_PATH) with arguments; stdout captured, stderr
// discarded.

#include <sys/wait.h>

#include <array>
#include <cstdio>
#include <string>

namespace jointrig::test {

struct CliResult {
  int status;
  std::string out;
};

inline CliResult run_cli(const std::string& args) {
  const std::string cmd = std::string(JOINTRIG_CLI_PATH) + " " + args + " 2>/dev/null";
  FILE* p = popen(cmd.c_str(), "r");
  std::string out;
  std::array<char, 4096> buf{};
  while (std::fgets(buf.data(), buf.size(), p) != nullptr) out += buf.data();
  const int rc = pclose(p);
  return {WEXITSTATUS(rc), out};
}

}  // namespace jointrig::test
