#include "daemon/engine/rig_check_json.hpp"

namespace jointrig {

boost::json::object rig_check_json(const RigCheckReport& report) {
  boost::json::array rows;
  for (const auto& r : report.rows) {
    rows.push_back(boost::json::object{{"check", r.check},
                                       {"channel", r.channel},
                                       {"result", to_string(r.result)},
                                       {"value", r.value},
                                       {"unit", r.unit},
                                       {"expected", r.expected},
                                       {"detail", r.detail}});
  }
  const double fraction =
      report.peak_torque_Nm > 0.0 ? report.pulse_torque_Nm / report.peak_torque_Nm : 0.0;
  return {{"passed", report.passed()},
          {"profile", report.profile},
          {"pulse",
           {{"iq_A", report.pulse_iq_A},
            {"torque_Nm", report.pulse_torque_Nm},
            {"peak_torque_Nm", report.peak_torque_Nm},
            {"fraction", fraction},
            {"half_s", report.pulse_s}}},
          {"rows", std::move(rows)}};
}

}  // namespace jointrig
