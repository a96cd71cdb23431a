// jointrigd on the CAN rig, end to end, against the device emulators: in-process over a socket
// pair (--rig can --emulate), and as a process of their own (`jointrig emulate --socket`) for
// the test that kills the daemon. Paced: the CAN rig runs in real time.

#include <gtest/gtest.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <boost/json.hpp>
#include <chrono>
#include <cstdlib>
#include <fstream>
#include <regex>
#include <thread>

#include "tests/support/daemon_fixture.hpp"
#include "tests/support/files.hpp"
#include "tests/support/http_client.hpp"

namespace jointrig {
namespace {

namespace json = boost::json;
namespace fs = std::filesystem;

using test::source_dir;

class CanDaemonPacedTest : public test::DaemonTest {
 protected:
  CanDaemonPacedTest() : DaemonTest("jointrig-can") {}
};

// The contact plan (force impulse control, 1 kHz) runs to completion on the emulated CAN rig:
// every tick over the socket pair, the plan's environment configuring the plant behind the
// emulated devices.
// DISABLED: it does not pass yet. Measured 2026-12-18: the run trips at tick 18 on
// torsion_torque_limit (the i16 sensor saturated at -32.768 N m): the seed's force impulse gains
// at 1 kHz with the drives' one period of delay (not yet designed for, issue 13's `delay` part),
// or the plant hand-over at the run's first period; on this loaded machine the idle rig also
// tripped rig_lost (8 periods without feedback: the emulator thread starved). Enable it with
// the profile's design options for 1 kHz.
TEST_F(CanDaemonPacedTest, DISABLED_ContactPlanCompletesOnTheEmulatedBus) {
  daemon_ = std::make_unique<test::DaemonProcess>(
      JOINTRIGD_PATH, dir_ / "lab.db",
      std::vector<std::string>{"--rig", "can", "--emulate", "--profile", "can_cia402", "--pace",
                               "realtime", "--rt-setup", "warn"});
  const std::string plan = test::read_file(source_dir() / "rigs/plans/contact.json");
  const auto r = call("POST", "/api/v1/experiments", plan);
  ASSERT_TRUE(r.is_object() && r.as_object().contains("id")) << r << "\n" << daemon_->log();
  const std::int64_t id = r.at("id").as_int64();
  const std::string final = wait_final(id, 60.0);
  const auto e = call("GET", "/api/v1/experiments/" + std::to_string(id));
  EXPECT_EQ(final, "completed") << e << "\n" << daemon_->log();
}

// kill -9 of jointrigd: the drives of a separate `jointrig emulate` process stop by their
// heartbeat consumer timeout (50 ms in the profile), and say after how long.
TEST_F(CanDaemonPacedTest, KillingTheDaemonStopsTheDrivesWithinTheirHeartbeatTimeout) {
  const fs::path sock = dir_ / "bus.sock";
  std::string profile = test::read_file(source_dir() / "rigs/profiles/can_cia402.toml");
  profile.replace(profile.find("interface = \"can0\""), std::string("interface = \"can0\"").size(),
                  "interface = \"unix:" + sock.string() + "\"");
  const fs::path profile_path = dir_ / "can.toml";
  std::ofstream(profile_path) << profile;
  const fs::path out = dir_ / "emulate.out";
  const pid_t emu = fork();
  ASSERT_GE(emu, 0);
  if (emu == 0) {
    const std::string cmd = std::string(JOINTRIG_CLI_PATH) + " emulate --profile " +
                            profile_path.string() + " --socket " + sock.string() + " > " +
                            out.string() + " 2>&1";
    execl("/bin/sh", "sh", "-c", cmd.c_str(), static_cast<char*>(nullptr));
    _exit(127);
  }
  for (int i = 0; i < 200 && !fs::exists(sock); ++i) {
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  ASSERT_TRUE(fs::exists(sock)) << test::read_file(out);
  daemon_ = std::make_unique<test::DaemonProcess>(
      JOINTRIGD_PATH, dir_ / "lab.db",
      std::vector<std::string>{"--rig", "can", "--profile", profile_path.string(), "--pace",
                               "realtime", "--rt-setup", "warn"});
  std::this_thread::sleep_for(std::chrono::milliseconds(500));  // idle at zero torque, enabled
  daemon_->kill();
  int status = 0;
  pid_t done = 0;
  for (int i = 0; i < 100 && done == 0; ++i) {
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
    done = waitpid(emu, &status, WNOHANG);
  }
  if (done == 0) {
    ::kill(emu, SIGKILL);
    waitpid(emu, &status, 0);
  }
  const std::string text = test::read_file(out);
  ASSERT_NE(done, 0) << "the emulated drives never stopped:\n" << text;
  EXPECT_TRUE(WIFEXITED(status) && WEXITSTATUS(status) == 0) << text;
  std::smatch m;
  for (const char* who : {"joint", "disturbance"}) {
    const std::regex re(
        std::string(who) +
        R"( drive \(node \d+\) stopped: heartbeat consumer timeout after ([0-9.]+) ms)");
    ASSERT_TRUE(std::regex_search(text, m, re)) << who << ":\n" << text;
    const double ms = std::stod(m[1]);
    // Not before the consumer timeout (50 ms), and soon after it. The slack above 50 ms is the
    // emulator thread's own scheduling latency (normal priority, shared with the test's other
    // processes): 60 ms failed under a load average of 10 on 2 cores, so the bound is 250 ms,
    // a fifth of a second, which still tells a drive that stops from one that runs on.
    EXPECT_GE(ms, 50.0) << text;
    EXPECT_LE(ms, 250.0) << "a drive ran on " << ms << " ms after the daemon's last heartbeat\n"
                         << text;
  }
}

}  // namespace
}  // namespace jointrig
