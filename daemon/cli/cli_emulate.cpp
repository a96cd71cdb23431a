// jointrig emulate --profile P --socket PATH [--accept-timeout S]
// The CAN devices of a profile's [can] section (rigs/can/can_emulator.hpp), with its [sim] plant
// behind them, as a process of their own on a named SOCK_SEQPACKET socket: a jointrigd whose
// profile says can.interface = "unix:PATH" drives them as it would a real bus. When the daemon
// dies the devices run on until their heartbeat consumer or watchdog stops them, print that,
// and the process exits 0. One line on stdout per event.
//
// Fault injection for the tests that drive a daemon through it (rigs/can/can_emulator.hpp's
// CanFaults), one command a line on stdin, each acknowledged on stdout ("fault: <command>"):
//   drop_feedback on|off   no feedback frames at all
//   joint_fault on|off     the joint drive faults (statusword bit 3 / ODrive axis error)
//   bus_off                an error frame: the controller went bus-off
// An unknown command is answered "fault: unknown command: <line>" and changes nothing.
#include <csignal>
#include <iostream>
#include <thread>

#include "daemon/cli/cli.hpp"
#include "rigs/can/can_emulator.hpp"
#include "rigs/profile/profile.hpp"

namespace jointrig::cli {

namespace {
std::atomic<bool> g_stop{false};
extern "C" void on_signal(int /*signal*/) {
  g_stop.store(true);
}
}  // namespace

Verb add_emulate(CLI::App& app, const Common& /*common*/) {
  auto* cmd = app.add_subcommand("emulate", "Emulate a profile's CAN devices on a named socket");
  struct Options {
    std::string profile;
    std::string socket;
    double accept_timeout_s = 60.0;
  };
  auto o = std::make_shared<Options>();
  cmd->add_option("--profile", o->profile, "Rig profile with a [can] section")->required();
  cmd->add_option("--socket", o->socket, "Path of the SOCK_SEQPACKET socket to listen at")
      ->required();
  cmd->add_option("--accept-timeout", o->accept_timeout_s,
                  "Seconds to wait for the daemon to connect");
  return [o]() -> int {
    const RigProfile profile = load_profile(o->profile);
    if (!profile.has_can) throw BadInput("--profile", profile.source + " has no [can] section");
    if (!(o->accept_timeout_s > 0.0)) throw BadInput("--accept-timeout", "must be positive");
    SeqPacketListener listener(o->socket);
    std::signal(SIGTERM, on_signal);
    std::signal(SIGINT, on_signal);
    std::cout << "listening on " << o->socket << std::endl;
    auto bus = listener.accept(o->accept_timeout_s, profile.can.fd);
    if (!bus) {
      std::cerr << "jointrig: emulate: nobody connected to " << o->socket << " within "
                << o->accept_timeout_s << " s\n";
      return kExitFailed;
    }
    std::cout << "connected" << std::endl;
    CanEmulator emulator(profile, std::move(bus));
    emulator.on_event([](const std::string& line) { std::cout << line << std::endl; });
    // Detached: it may be blocked in a read of stdin when the devices stop and the process ends.
    std::thread([&emulator, &faults = emulator.faults()] {
      std::string line;
      while (std::getline(std::cin, line)) {
        bool known = true;
        if (line == "drop_feedback on" || line == "drop_feedback off") {
          faults.drop_feedback.store(line.ends_with("on"));
        } else if (line == "joint_fault on" || line == "joint_fault off") {
          faults.joint_fault.store(line.ends_with("on"));
        } else if (line == "bus_off") {
          faults.bus_off.store(true);
        } else {
          known = false;
        }
        std::cout << (known ? "fault: " : "fault: unknown command: ") << line;
        if (known) std::cout << " at period " << emulator.periods();
        std::cout << std::endl;
      }
    }).detach();
    emulator.run(g_stop);
    std::cout << "exiting after " << emulator.periods() << " periods, "
              << emulator.heartbeat_timeouts() << " heartbeat timeouts" << std::endl;
    return kExitOk;
  };
}

}  // namespace jointrig::cli
