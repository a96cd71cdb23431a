#pragma once
// The one JSON form of a designed controller, printed by `jointrig design --json` and returned by
// POST /api/v1/analysis/design: gains, and the derived frequencies of the profile, where a
// design's own value (e.g. omega_ae for its K_en) replaces the profile's of the same name.

#include <boost/json.hpp>
#include <string>
#include <utility>
#include <vector>

#include "rigs/profile.hpp"
#include "rt_core/controller.hpp"

namespace jointrig {

/// omega_a, omega_r, omega_ae, omega_ar of the plant, then the design's frequencies [rad/s].
std::vector<std::pair<std::string, double>> design_frequencies(const Design& design,
                                                               const PlantParams& plant);

/// {"controller", "profile", "reference", "gains": {...}, "frequencies": {...}}.
boost::json::object design_document(const Design& design, const RigProfile& profile);

}  // namespace jointrig
