#include "rigs/rig_factory.hpp"

#include <functional>
#include <map>
#include <stdexcept>

#include "rigs/can/can_rig.hpp"
#include "rigs/sim/sim_bench.hpp"
#include "rt_core/loop/rt_loop.hpp"

namespace jointrig {

namespace {

using Maker = std::function<std::unique_ptr<Rig>(const RigProfile&, const RigOptions&)>;

std::map<std::string, Maker>& makers() {
  static std::map<std::string, Maker> m = {
      {"sim",
       [](const RigProfile& p, const RigOptions&) -> std::unique_ptr<Rig> {
         return std::make_unique<SimBench>(p.sim, p.period_s);
       }},
      {"can", [](const RigProfile& p, const RigOptions&) { return make_can_rig(p); }},
      {"can-emulated", [](const RigProfile& p, const RigOptions& o) {
         return make_emulated_can_rig(p, o.emulator_priority);
       }}};
  return m;
}

}  // namespace

std::unique_ptr<Rig> make_rig(const RigProfile& profile, const RigOptions& options) {
  const auto it = makers().find(options.kind);
  if (it == makers().end()) {
    std::string known;
    for (const auto& k : rig_kinds()) known += (known.empty() ? "" : ", ") + k;
    throw std::invalid_argument("rig: unknown rig kind '" + options.kind + "' (known: " + known +
                                ")");
  }
  return it->second(profile, options);
}

void register_rig_kind(const std::string& kind, RigMaker maker) {
  makers()[kind] = [maker = std::move(maker)](const RigProfile& p, const RigOptions&) {
    return maker(p);
  };
}

std::vector<std::string> rig_kinds() {
  std::vector<std::string> k;
  for (const auto& [name, maker] : makers()) k.push_back(name);
  return k;
}

std::vector<std::string> rig_recording_channels(const RigProfile& profile,
                                                const RigOptions& options) {
  const auto rig = make_rig(profile, options);
  return recording_channels(rig->channels());
}

}  // namespace jointrig
