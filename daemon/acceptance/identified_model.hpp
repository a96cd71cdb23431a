#pragma once
// The identified model of a joint (issue 14): the nominal rig profile of its variant with the
// battery's identified plant and friction values (TestOutput::identified) in [sim.plant], as a
// TOML rig profile that `--profile` loads. The same plan can then run on a simulated twin of
// that very joint.

#include <boost/json/object.hpp>
#include <string>

#include "rigs/profile/profile.hpp"

namespace jointrig::acceptance {

/// The profile text: `nominal_text` (the nominal profile's TOML) with each identified key set in
/// [sim.plant], [rig] name "<nominal name>-<serial>" and a description naming the serial and the
/// recipe's hash. The result is checked by parsing it (parse_profile()): an identified key that
/// [sim.plant] does not know, or a value it refuses, throws ProfileError naming
/// "identified.<key>" (or the profile's field).
std::string identified_profile_toml(const std::string& nominal_text, const RigProfile& nominal,
                                    const boost::json::object& identified,
                                    const std::string& serial, const std::string& recipe_sha256);

}  // namespace jointrig::acceptance
