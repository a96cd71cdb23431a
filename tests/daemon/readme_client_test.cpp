// The README's "Command-line client" block, run line by line against a real paced jointrigd, so
// that its examples stay true: every `jointrig` line of the block must exit 0, in order.

#include <gtest/gtest.h>

#include <boost/json.hpp>
#include <filesystem>
#include <sstream>
#include <string>
#include <vector>

#include "tests/daemon/cli/run_cli.hpp"
#include "tests/support/daemon_process.hpp"
#include "tests/support/files.hpp"

namespace jointrig {
namespace {

namespace fs = std::filesystem;

// The indented lines of the README section `title` that start with "jointrig ", comments cut.
std::vector<std::string> readme_commands(const std::string& title) {
  const std::string readme = test::read_file(fs::path(JOINTRIG_SOURCE_DIR_PATH) / "README.md");
  const auto begin = readme.find("\n## " + title + "\n");
  if (begin == std::string::npos) return {};
  const auto end = readme.find("\n## ", begin + 1);
  std::istringstream in(readme.substr(begin, end - begin));
  std::vector<std::string> commands;
  for (std::string line; std::getline(in, line);) {
    if (line.rfind("    jointrig ", 0) != 0) continue;
    line = line.substr(4);
    if (const auto hash = line.find("  #"); hash != std::string::npos) line.resize(hash);
    while (!line.empty() && line.back() == ' ') line.pop_back();
    commands.push_back(line);
  }
  return commands;
}

// Paced: the 16.5 s frf experiment is still running when the block queues, cancels and aborts.
TEST(ReadmePacedTest, TheCommandLineClientExamplesRunAsWritten) {
  const fs::path dir =
      fs::temp_directory_path() / ("jointrig-readme-" + std::to_string(::getpid()));
  fs::remove_all(dir);
  fs::create_directories(dir);
  fs::create_directory_symlink(fs::path(JOINTRIG_SOURCE_DIR_PATH) / "rigs", dir / "rigs");
  const std::vector<std::string> commands = readme_commands("Command-line client");
  ASSERT_GE(commands.size(), 8u) << "the README's client block is missing";
  {
    test::DaemonProcess daemon(JOINTRIGD_PATH, dir / "lab.db", {"--pace", "realtime"});
    const std::string env = "cd " + dir.string() + " && env -u JOINTRIG_TOKEN JOINTRIG_URL=" +
                            "http://127.0.0.1:" + std::to_string(daemon.port()) + " ";
    for (const auto& command : commands) {
      const std::string bin = std::string(JOINTRIG_CLI_PATH) + command.substr(8);
      const auto r = test::run_command(env + bin + " 2>&1");
      EXPECT_EQ(r.status, 0) << command << "\n" << r.out;
    }
    EXPECT_TRUE(fs::exists(dir / "step-1" / "samples.h5"));
    EXPECT_TRUE(fs::exists(dir / "step-1" / "experiment.json"));
  }
  fs::remove_all(dir);
}

}  // namespace
}  // namespace jointrig
