#pragma once
// The bring-up check's report (rigs/can/rig_check.hpp) as JSON: what `jointrig rig check --json`
// prints and POST /api/v1/rig/check answers (web/API.md "Rig check").

#include <boost/json.hpp>

#include "rigs/can/rig_check.hpp"

namespace jointrig {

/// {passed, profile, pulse {iq_A, torque_Nm, peak_torque_Nm, fraction, half_s}, rows [{check,
/// channel, result, value, unit, expected, detail}]}.
boost::json::object rig_check_json(const RigCheckReport& report);

}  // namespace jointrig
