#pragma once
// The battery's tests (one file each in this folder), for registry.cpp.

#include "daemon/acceptance/acceptance_test.hpp"

namespace jointrig::acceptance {

const AcceptanceTest& self_check_test();
const AcceptanceTest& kt_test();
const AcceptanceTest& breakaway_test();
const AcceptanceTest& friction_test();
const AcceptanceTest& torque_twist_test();
const AcceptanceTest& frf_test();
const AcceptanceTest& drivability_test();
const AcceptanceTest& ttc_step_test();
const AcceptanceTest& contact_test();
const AcceptanceTest& ke_robustness_test();

}  // namespace jointrig::acceptance
