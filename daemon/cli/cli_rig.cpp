// jointrig rig check --profile P [--emulate [--emulate-fault F]...] [--pulse-fraction F]
//                    [--pulse-s S] [--json]
// The bring-up check of a CAN rig (rigs/can/rig_check.hpp) on a bus no daemon drives: finds the
// devices, reads their identity and firmware, checks their heartbeats and, with a small bounded
// current pulse (at most 10 % of the peak torque K_t limits.current_A, for at most 0.1 s each
// way), the signs. Prints one row per check (--json: the report of
// daemon/engine/rig_check_json.hpp). Exit 0 when every check passed, 1 when one failed (or a device
// did not answer), 2 for bad input. With a jointrigd running on the rig, POST /api/v1/rig/check
// runs the same check through the daemon's loop.
#include <iostream>

#include "daemon/cli/cli.hpp"
#include "daemon/engine/rig_check_json.hpp"
#include "rigs/can/can_emulator.hpp"
#include "rigs/can/can_rig.hpp"
#include "rigs/can/rig_check.hpp"
#include "rigs/profile/profile.hpp"

namespace jointrig::cli {

Verb add_rig(CLI::App& app, const Common& common) {
  auto* rig = app.add_subcommand("rig", "Work with the rig itself (no daemon)");
  rig->require_subcommand(1);
  auto* check = rig->add_subcommand(
      "check", "Bring-up check of a CAN rig: devices, identity, heartbeats, signs");
  struct Options {
    std::string profile;
    bool emulate = false;
    std::vector<std::string> faults;
    RigCheckOptions check;
  };
  auto o = std::make_shared<Options>();
  check->add_option("--profile", o->profile, "Rig profile with a [can] section")->required();
  check->add_flag("--emulate", o->emulate,
                  "Against the in-process device emulators (socket pair), not the bus");
  check->add_option("--emulate-fault", o->faults,
                    "With --emulate: a wiring mistake to show (flip_joint_encoder, "
                    "flip_load_encoder, flip_torque_sensor); repeatable");
  check->add_option(
      "--pulse-fraction", o->check.pulse_fraction,
      "Pulse torque as a fraction of the peak torque K_t * limits.current_A, (0, 0.10] "
      "(default 0.05)");
  check->add_option("--pulse-s", o->check.pulse_s,
                    "Length of each half of the pulse [s], 10 periods .. 0.1 (default 0.04)");
  return [o, &common, check]() -> int {
    if (!check->parsed()) return kExitBadInput;
    const RigProfile profile = load_profile(o->profile);
    if (!profile.has_can) throw BadInput("--profile", profile.source + " has no [can] section");
    try {
      o->check.validate(profile.period_s);
    } catch (const FieldError& e) {
      throw BadInput(e.field() == "pulse_s" ? "--pulse-s" : "--pulse-fraction",
                     e.what() + e.field().size() + 2);
    }
    if (!o->faults.empty() && !o->emulate) {
      throw BadInput("--emulate-fault", "needs --emulate");
    }
    std::vector<std::atomic<bool> CanFaults::*> faults;
    for (const auto& f : o->faults) {
      if (f == "flip_joint_encoder") {
        faults.push_back(&CanFaults::flip_joint_encoder);
      } else if (f == "flip_load_encoder") {
        faults.push_back(&CanFaults::flip_load_encoder);
      } else if (f == "flip_torque_sensor") {
        faults.push_back(&CanFaults::flip_torque_sensor);
      } else {
        throw BadInput("--emulate-fault", "unknown fault '" + f +
                                              "' (known: flip_joint_encoder, flip_load_encoder, "
                                              "flip_torque_sensor)");
      }
    }
    std::unique_ptr<Rig> made = o->emulate ? make_emulated_can_rig(profile) : make_can_rig(profile);
    auto& rig = static_cast<CanRig&>(*made);
    RigCheckReport report;
    try {
      rig.configure();  // finds every drive (its heartbeat) or throws naming the silent one
      for (auto f : faults) (rig.emulator()->faults().*f).store(true);
      report = run_rig_check(rig, profile, o->check);
    } catch (const std::runtime_error& e) {
      report.profile = profile.name;
      report.rows.push_back({"devices found", "bus " + profile.can.interface,
                             RigCheckRow::Result::fail, 0.0, "text", "every device answers",
                             e.what()});
    }
    if (common.json) {
      print_json(rig_check_json(report));
    } else {
      std::cout << "rig check: " << profile.name << " on "
                << (o->emulate ? "the emulated bus" : profile.can.interface) << "\n"
                << report.table();
    }
    return report.passed() ? kExitOk : kExitFailed;
  };
}

}  // namespace jointrig::cli
