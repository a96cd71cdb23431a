// The ltc_dob controller (Fig. 2.8) against its back-forward drivability (2.26) with (2.11), built
// here from the printed formula (it includes D_m and the DOB and LTOB bandwidths).

#include <gtest/gtest.h>

#include <cmath>

#include "rigs/profile/profile.hpp"
#include "rt_core/controllers/controller.hpp"
#include "rt_core/linear/closed_loop.hpp"
#include "rt_core/linear/plant_model.hpp"
#include "tests/support/closed_loop_sim.hpp"
#include "tests/support/controller_probe.hpp"
#include "tests/support/transfer_function.hpp"

namespace jointrig {
namespace {

constexpr double kTs = 125e-6;
using cd = std::complex<double>;

PlantParams nominal() {
  return load_profile("default").plant;
}

// (2.26): -1/(s+g_dl)^3 [K_s/J_l C_t g_dl^3 (s + g_dm) + 1/J_l s {s^2 + (g_dm + D_m/J_m) s
// + K_s/(J_m R_g^2)} (s + g_dl)^3] / D_en^DOB(s), with D_en^DOB of (2.11).
test::TransferFunction g_bf_226(const PlantParams& p, const Design& d) {
  const double jm = p.Jm_kgm2, jl = p.Jl_kgm2, ks = p.Ks_Nm_rad, rg = p.Rg, dm = p.Dm_Nms_rad;
  const double gl = d.gain("g_dl_rad_s"), gm = d.gain("g_dm_rad_s"), ct = d.gain("C_t_per_kgm2");
  const test::Poly cube = test::poly_from_poles({gl, gl, gl});
  const test::Poly quad{ks / (jm * rg * rg), gm + dm / jm, 1.0};
  test::Poly num = test::polymul(test::polymul({0.0, 1.0 / jl}, quad), cube);
  const double k = ks / jl * ct * gl * gl * gl;
  num[0] += k * gm;
  num[1] += k;
  for (auto& v : num) v = -v;
  const test::Poly den_dob{ks / jl * (gm + dm / jm), ks * (1.0 / (jm * rg * rg) + 1.0 / jl),
                           gm + dm / jm, 1.0};  // (2.11)
  return {num, test::polymul(cube, den_dob)};
}

TEST(ControllerLtcDob, BackForwardDrivabilityIs226) {
  const PlantParams p = nominal();  // with motor friction D_m, as (2.26) has it
  ASSERT_GT(p.Dm_Nms_rad, 0.0);
  for (const double g_dl : {350.0, 800.0}) {
    const Controller c = make_controller({"ltc_dob", {{"g_dl_rad_s", g_dl}}, {}}, p, kTs);
    const auto expected = g_bf_226(p, c.design());
    const StateSpace m =
        close_loop(c.diagram(), two_inertia_model(p, {}), {"plant.a_l_rad_s2"}).linear_model();
    for (const double w : test::logspace(1.0, 1e4, 50)) {
      const cd h = m.frequency_response(w)(0, 1);
      EXPECT_LT(std::abs(h - expected.at_omega(w)), 1e-9 * std::abs(expected.at_omega(w))) << w;
    }
  }
}

// Time domain: a 1 N m external torque step, load acceleration against the exact step response
// of (2.26) over 100 ms. At Ts = 125 us the sampled loop (each block ZOH-discretised, the current
// held over the period) differs from the continuous (2.26) by about 1.7 % NRMSE, and the
// difference halves with Ts: it is the sampling, not the structure (which the frequency-domain
// test above holds to 1e-9).
TEST(ControllerLtcDob, StepResponseMatches226) {
  const PlantParams p = nominal();
  const std::pair<double, double> cases[] = {{125e-6, 0.02}, {31.25e-6, 0.005}};
  for (const auto& [ts, limit] : cases) {
    Controller c = make_controller({"ltc_dob", {}, {}}, p, ts);
    const int n = static_cast<int>(std::lround(0.1 / ts));
    const auto y =
        test::simulate_loop(
            c, two_inertia_model(p, {}), [](double) { return 0.0; }, [](double) { return 1.0; }, n)
            .channel("a_l_rad_s2");
    const double e = test::nrmse(y, test::step_response(g_bf_226(p, c.design()), ts, n));
    EXPECT_LT(e, limit) << ts;
    RecordProperty("nrmse_226_Ts_" + std::to_string(ts), std::to_string(e));
  }
}

TEST(ControllerLtcDob, NamedSignalsAndAllocationFreeStep) {
  Controller c = make_controller({"ltc_dob", {}, {}}, nominal(), kTs);
  EXPECT_GE(c.signal_index("tau_ext_hat_Nm"), 0);
  EXPECT_GE(c.signal_index("a_m_ref_rad_s2"), 0);
  const test::StepProbe probe = test::probe_steps(c);
  EXPECT_EQ(probe.allocations, 0u);
  EXPECT_TRUE(std::isfinite(probe.sum));
}

}  // namespace
}  // namespace jointrig
