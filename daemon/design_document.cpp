#include "daemon/design_document.hpp"

#include <algorithm>

namespace jointrig {

namespace {

boost::json::object to_object(const std::vector<std::pair<std::string, double>>& values) {
  boost::json::object o;
  for (const auto& [k, v] : values) o[k] = v;
  return o;
}

}  // namespace

std::vector<std::pair<std::string, double>> design_frequencies(const Design& d,
                                                               const PlantParams& p) {
  std::vector<std::pair<std::string, double>> freq = {
      {"omega_a_rad_s", p.omega_a()},
      {"omega_r_rad_s", p.omega_r()},
      {"omega_ae_rad_s", p.omega_ae()},
      {"omega_ar_rad_s", p.omega_ar()},
  };
  for (const auto& kv : d.frequencies) {
    const auto it =
        std::find_if(freq.begin(), freq.end(), [&](const auto& f) { return f.first == kv.first; });
    if (it == freq.end()) {
      freq.push_back(kv);
    } else {
      it->second = kv.second;
    }
  }
  return freq;
}

boost::json::object design_document(const Design& d, const RigProfile& profile) {
  return {{"controller", d.controller},
          {"profile", profile.name},
          {"reference", d.reference},
          {"gains", to_object(d.gains)},
          {"frequencies", to_object(design_frequencies(d, profile.plant))}};
}

}  // namespace jointrig
