// libFuzzer target: experiment plan parsing and validation (daemon/plan/plan.hpp).
//
// The bytes are a plan's JSON text. parse_plan() and, for plans that parse, check_plan() against
// the default profile and sim_config_for() may reject them only by throwing std::invalid_argument
// (PlanError is one); any other exception escapes and aborts, and a crash, a sanitizer report or
// a hang is a finding. Commands: README.md, "Fuzzing".

#include <cstddef>
#include <cstdint>
#include <stdexcept>
#include <string_view>

#include "daemon/plan/plan.hpp"
#include "rigs/profile/profile.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  static const jointrig::RigProfile profile = jointrig::load_profile("default");
  const std::string_view text(reinterpret_cast<const char*>(data), size);
  try {
    const auto plan = jointrig::parse_plan(text);
    jointrig::check_plan(*plan, profile);
    (void)jointrig::sim_config_for(*plan, profile);
  } catch (const std::invalid_argument&) {
    // A rejected plan: the documented failure mode.
  }
  return 0;
}
