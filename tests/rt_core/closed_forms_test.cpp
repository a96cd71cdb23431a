// The generic closed loops (controller diagram as the tick runs it, closed around the linear
// plant, interconnected by Diagram::linear_model) against the dissertation's printed closed
// forms. Each closed form is written out here independently, from the printed formula.

#include <gtest/gtest.h>

#include <complex>
#include <functional>

#include "rigs/profile.hpp"
#include "rt_core/analysis/drivability.hpp"
#include "rt_core/analysis/frequency_response.hpp"
#include "rt_core/analysis/joint_loop.hpp"

namespace jointrig::analysis {
namespace {

using cd = std::complex<double>;

const RigProfile& profile() {
  static const RigProfile p = load_profile("default");
  return p;
}

// At least 20 log-spaced frequencies from 1 to 1e4 rad/s, relative error below 1e-6.
void expect_matches(const StateSpace& sys, const std::function<cd(cd)>& closed_form,
                    const char* what) {
  const FrequencyResponse fr(sys);
  for (const double w : logspace(1.0, 1e4, 24)) {
    const cd expected = closed_form(cd(0.0, w));
    const cd got = fr.siso_at(w);
    EXPECT_LT(std::abs(got - expected), 1e-6 * std::abs(expected))
        << what << " at " << w << " rad/s: got " << got << ", closed form " << expected;
  }
}

DrivabilityMatrix free_load_drivability(const ControllerSpec& spec) {
  JointLoopOptions o;
  o.ke_ratio = 0.0;
  return drivability_matrix(joint_loop(spec, profile().plant, profile().period_s, o));
}

// (2.10)-(2.11): back-forward drivability of the two-inertia system with a DOB (Fig. 2.6).
TEST(ClosedForms, DobBackForwardDrivability_2_10) {
  const PlantParams& p = profile().plant;
  const double g = 500.0;
  const auto gbf = free_load_drivability({"dob", {{"g_dm_rad_s", g}}, {}}).G_bf;
  const double Jm = p.Jm_kgm2, Jl = p.Jl_kgm2, Ks = p.Ks_Nm_rad, Rg = p.Rg, Dm = p.Dm_Nms_rad;
  expect_matches(
      gbf,
      [&](cd s) {
        const cd den = s * s * s + (g + Dm / Jm) * s * s +
                       Ks * (1.0 / (Jm * Rg * Rg) + 1.0 / Jl) * s +
                       Ks / Jl * (g + Dm / Jm);                                    // (2.11)
        return -s / Jl * (s * s + (g + Dm / Jm) * s + Ks / (Jm * Rg * Rg)) / den;  // (2.10)
      },
      "G_bf^DOB");
}

}  // namespace
}  // namespace jointrig::analysis
