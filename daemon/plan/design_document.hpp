#pragma once
// The one JSON form of a designed controller, printed by `jointrig design --json` and returned by
// POST /api/v1/analysis/design:
//   {"controller", "profile", "reference",
//    "Ken_Nm_rad": the K_en the environment frequencies are given at (the design's own K_en
//                  option where it has one, else the profile's),
//    "gains": {name: SI value}, "frequencies": {name: value}, "units": {name: unit} for every
//    key of gains and frequencies ("-" for a ratio), "notes": {name: text} (e.g. what H_r is)}.
// "frequencies" always holds the plant's, at that K_en:
//   omega_a_rad_s  = sqrt(K_sn / J_ln)                         anti-resonance, free load (2.32)
//   omega_r_rad_s  = sqrt(K_sn / (J_mn R_g^2) + K_sn / J_ln)   resonance, free load
//   omega_ae_rad_s = sqrt(K_en / J_ln)                         (2.37)
//   omega_re_rad_s = sqrt((K_en + K_sn) / J_ln)                resonance with the environment:
//                    omega_ar (2.36), Table 2.2; omega_re, Table 4.3; omega_re^Plant, Table 5.1
// then the design's own (rt_core Design::frequencies), e.g. omega_re_errc_rad_s (4.5), H_r and
// tau_c_s for the ERRC family, H_r (2.48) and the RRC resonances for rrc_ltc, g_ts_rad_s for the
// TTCs.

#include <boost/json.hpp>
#include <string>
#include <utility>
#include <vector>

#include "rigs/profile/profile.hpp"
#include "rt_core/controllers/controller.hpp"

namespace jointrig {

/// The plant's frequencies (above) at the design's K_en, then the design's own.
std::vector<std::pair<std::string, double>> design_frequencies(const Design& design,
                                                               const PlantParams& plant);

/// The SI unit of a gain or frequency of `controller`'s design ("-" for a ratio); throws
/// std::logic_error for a key without one (a test holds every controller's keys to this).
std::string design_unit(const std::string& controller, const std::string& key);

/// The document above.
boost::json::object design_document(const Design& design, const RigProfile& profile);

}  // namespace jointrig
