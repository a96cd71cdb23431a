#include "daemon/plan/design_document.hpp"

#include <algorithm>
#include <map>
#include <stdexcept>

namespace jointrig {

namespace {

boost::json::object to_object(const std::vector<std::pair<std::string, double>>& values) {
  boost::json::object o;
  for (const auto& [k, v] : values) o[k] = v;
  return o;
}

double ken_of(const Design& d, const PlantParams& p) {
  for (const auto& [k, v] : d.gains) {
    if (k == "Ken_Nm_rad") return v;
  }
  return p.Ke_Nm_rad;
}

}  // namespace

std::vector<std::pair<std::string, double>> design_frequencies(const Design& d,
                                                               const PlantParams& p) {
  PlantParams at_ken = p;
  at_ken.Ke_Nm_rad = ken_of(d, p);
  std::vector<std::pair<std::string, double>> freq = {
      {"omega_a_rad_s", p.omega_a()},
      {"omega_r_rad_s", p.omega_r()},
      {"omega_ae_rad_s", at_ken.omega_ae()},
      {"omega_re_rad_s", at_ken.omega_ar()},
  };
  for (const auto& kv : d.frequencies) {
    const auto it =
        std::find_if(freq.begin(), freq.end(), [&](const auto& f) { return f.first == kv.first; });
    if (it == freq.end()) {
      freq.push_back(kv);
    } else {
      it->second = kv.second;  // the design's own value, at the same K_en
    }
  }
  return freq;
}

std::string design_unit(const std::string& controller, const std::string& key) {
  // Gains and frequencies by name; where two controllers use one name for different quantities
  // (force impulse control's Kp is the ERRC's Ki renamed), the controller's entry comes first.
  static const std::map<std::string, std::string> by_controller = {
      {"force_impulse/Kv", "(rad/s)/(N m)"},        // (5.7)
      {"force_impulse/Kp", "(rad/s)/(N m s)"},      // (5.6)
      {"force_impulse_ltc/Kv", "(rad/s)/(N m)"},    // (5.7)
      {"force_impulse_ltc/Kp", "(rad/s)/(N m s)"},  // (5.6)
  };
  static const std::map<std::string, std::string> by_key = {
      // DOB, MNC, LTOB, VDO, LVOB bandwidths and the velocity loop (Figs. 2.6, 3.2, 4.8)
      {"g_dm_rad_s", "rad/s"},
      {"g_dl_rad_s", "rad/s"},
      {"g_wl_rad_s", "rad/s"},
      {"omega_n_rad_s", "rad/s"},
      {"zeta", "-"},
      {"Kps_A_s_rad", "A s/rad"},  // (4.2)
      {"Kis_A_rad", "A/rad"},      // (4.3)
      {"k1_rad_s", "1/s"},
      {"k2", "rad/(s^2 N m)"},
      {"k3", "rad/(s^3 N m)"},
      {"C_t_per_kgm2", "1/(kg m^2)"},  // ltc_dob, Table 3.2
      {"Ken_Nm_rad", "N m/rad"},
      // rrc_ltc, Table 2.2
      {"alpha", "-"},
      {"K_vf", "A s/rad"},
      {"K_pf", "A/(N m)"},
      {"K_if", "A/(N m s)"},
      // ttc_mnc (3.18)-(3.21) and ttc_pid (A.5)-(A.9)
      {"K_i1", "A/(N m s)"},
      {"K_pt", "A/(N m)"},
      {"f_s", "A s/rad"},
      {"K_p", "A/(N m)"},
      {"K_i", "A/(N m s)"},
      {"K_d", "A s/(N m)"},
      {"g_pd_rad_s", "rad/s"},
      {"g_ts_rad_s", "rad/s"},
      // ERRC (4.9)-(4.11)
      {"gamma1", "-"},
      {"gamma2", "-"},
      {"gamma3", "-"},
      {"beta", "-"},
      {"Kp", "(rad/s)/(N m)"},
      {"Ki", "(rad/s)/(N m s)"},
      // derived
      {"H_r", "-"},
      {"tau_c_s", "s"},
      {"omega_a_rad_s", "rad/s"},
      {"omega_r_rad_s", "rad/s"},
      {"omega_ae_rad_s", "rad/s"},
      {"omega_re_rad_s", "rad/s"},
      {"omega_re_errc_rad_s", "rad/s"},
      {"omega_r_rrc_rad_s", "rad/s"},
      {"omega_r1_rad_s", "rad/s"},
      {"omega_r2_rad_s", "rad/s"},
      {"omega_r1_rrc_rad_s", "rad/s"},
      {"omega_r2_rrc_rad_s", "rad/s"},
  };
  if (const auto it = by_controller.find(controller + "/" + key); it != by_controller.end()) {
    return it->second;
  }
  if (const auto it = by_key.find(key); it != by_key.end()) return it->second;
  throw std::logic_error("design of " + controller + ": no unit for '" + key + "'");
}

boost::json::object design_document(const Design& d, const RigProfile& profile) {
  const auto frequencies = design_frequencies(d, profile.plant);
  boost::json::object units;
  for (const auto& [k, v] : d.gains) units[k] = design_unit(d.controller, k);
  for (const auto& [k, v] : frequencies) units[k] = design_unit(d.controller, k);
  boost::json::object notes;
  const bool has_h_r = std::any_of(frequencies.begin(), frequencies.end(),
                                   [](const auto& f) { return f.first == "H_r"; });
  if (has_h_r) {  // rrc_ltc's H_r is (2.48); the ERRC family's (4.12)
    notes["H_r"] = d.controller == "rrc_ltc"
                       ? "(2.48): omega_r2^RRC / omega_ar, the higher resonance of the "
                         "RRC-controlled joint with the environment over omega_ar = "
                         "omega_re_rad_s"
                       : "(4.12): omega_re^ERRC / omega_ae = omega_re_errc_rad_s / "
                         "omega_ae_rad_s, sqrt((gamma1 gamma2 - 1) gamma3 / gamma1)";
  }
  notes["omega_re_rad_s"] =
      "sqrt((K_en + K_sn) / J_ln): omega_ar of (2.36) and Table 2.2, omega_re of Table 4.3, "
      "omega_re^Plant of Table 5.1";
  return {{"controller", d.controller},
          {"profile", profile.name},
          {"reference", d.reference},
          {"Ken_Nm_rad", ken_of(d, profile.plant)},
          {"gains", to_object(d.gains)},
          {"frequencies", to_object(frequencies)},
          {"units", units},
          {"notes", notes}};
}

}  // namespace jointrig
