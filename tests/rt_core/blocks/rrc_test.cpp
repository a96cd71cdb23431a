#include "rt_core/blocks/rrc.hpp"

#include <gtest/gtest.h>

#include <cmath>

#include "rigs/profile/profile.hpp"
#include "rt_core/design/design_rrc.hpp"
#include "rt_core/linear/plant_model.hpp"
#include "tests/support/alloc_counter.hpp"
#include "tests/support/diagram_tools.hpp"
#include "tests/support/transfer_function.hpp"

namespace jointrig {
namespace {

using cd = std::complex<double>;

PlantParams nominal() {
  return load_profile("default").plant;
}

// omega_m / i~_q^ref of the joint (without friction, as normalised by the MNC) under RRC:
// (2.30)-(2.32) without environment and (2.43)-(2.47) with a bilateral K_e.
TEST(Rrc, MotorVelocityResponseIs230And243) {
  PlantParams p = nominal();
  p.Dm_Nms_rad = 0.0;
  const double jm = p.Jm_kgm2, jl = p.Jl_kgm2, ks = p.Ks_Nm_rad, rg = p.Rg, kt = p.Kt_Nm_A;
  for (const double alpha : {1.0, 4.0, 11.18}) {
    for (const double ke : {0.0, p.Ke_Nm_rad}) {
      PlantModelOptions o;
      o.Ke_Nm_rad = ke;
      Diagram d = test::plant_diagram(two_inertia_model(p, o), {"iq_tilde_A", "tau_ext_in_Nm"});
      d.block("rrc", Rrc::model({alpha, kt, rg}), {"iq_tilde_A", "tau_s_Nm"}, {"iq_ref_A"});
      d.output("omega_m_rad_s");
      const StateSpace cl = d.linear_model();
      const double jm_rrc = jm / alpha;                             // (2.32)
      const double w_a2 = ks / jl;                                  // (2.32)
      const double w_rrc2 = ks * alpha / (jm * rg * rg) + ks / jl;  // (2.31)
      const double d2 = (ke + ks) / jl + ks / (jm_rrc * rg * rg);   // (2.44)
      const double d0 = ks * ke / (jm_rrc * jl * rg * rg);          // (2.44)
      for (const double w : test::logspace(1.0, 1e4, 50)) {
        const cd s(0.0, w);
        const cd expected =
            ke == 0.0 ? kt / jm * alpha * (s * s + w_a2) / (s * (s * s + w_rrc2))  // (2.30)
                      : kt / jm_rrc * s * (s * s + (ke + ks) / jl) /
                            (s * s * s * s + d2 * s * s + d0);  // (2.43)
        const cd h = cl.frequency_response(w)(0, 0);
        EXPECT_LT(std::abs(h - expected), 1e-9 * std::abs(expected)) << alpha << " " << w;
      }
      if (ke > 0.0) {  // the resonances (2.45), (2.46) are the poles' imaginary parts
        const auto r = rrc_resonances_rad_s(p, ke, alpha);
        std::vector<double> imag;
        for (const auto& z : cl.poles()) imag.push_back(std::abs(z.imag()));
        for (const double wr : r) {
          double closest = 1e300;
          for (const double v : imag) closest = std::min(closest, std::abs(v - wr));
          EXPECT_LT(closest, 1e-6 * wr) << alpha;
        }
      }
    }
  }
}

TEST(Rrc, StepScalesCommandAndFeedsTorsionTorqueBack) {
  const Rrc::Params prm{11.18, 0.49, 50.0};
  const Rrc rrc(prm);
  EXPECT_NEAR(rrc.step(1.5, 0.0), 11.18 * 1.5, 1e-12);
  EXPECT_NEAR(rrc.step(0.0, 20.0), (1.0 - 11.18) * 20.0 / (50.0 * 0.49), 1e-12);
  EXPECT_NEAR(Rrc({1.0, 0.49, 50.0}).step(1.5, 20.0), 1.5, 1e-15);  // alpha = 1: no RRC
  test::AllocationGuard guard;
  double sum = 0.0;
  for (int k = 0; k < 100; ++k) sum += rrc.step(0.01 * k, 1.0);
  EXPECT_EQ(guard.allocations(), 0u);
  EXPECT_TRUE(std::isfinite(sum));
}

TEST(Rrc, InvalidParamsNameTheField) {
  try {
    Rrc rrc({0.0, 0.49, 50.0});
    FAIL() << "expected an exception";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("rrc.alpha"), std::string::npos) << e.what();
  }
  EXPECT_THROW(Rrc({2.0, -0.49, 50.0}), std::invalid_argument);
}

}  // namespace
}  // namespace jointrig
