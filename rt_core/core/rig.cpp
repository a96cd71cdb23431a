#include "rt_core/core/rig.hpp"

#include <stdexcept>

namespace jointrig {

std::unique_ptr<RigRunState> Rig::prepare_run(std::span<const RigSetting> settings) const {
  if (!settings.empty()) {
    throw std::invalid_argument("rig." + settings.front().key + ": the " + std::string(name()) +
                                " rig takes no settings (only a simulated rig does)");
  }
  return nullptr;
}

}  // namespace jointrig
