// Features of the back-forward drivability curves of Figs. 2.7, 2.10, 3.3, 3.5, 4.15 and 5.10,
// checked on the generic closed loops (the controllers' own diagrams around the linear plant,
// free load, K_e = 0), against 20 log10(1/J_ln) and the closed forms' limits.

#include "rt_core/analysis/drivability.hpp"

#include <gtest/gtest.h>

#include <algorithm>

#include "rigs/profile/profile.hpp"
#include "rt_core/analysis/frequency_response.hpp"
#include "rt_core/analysis/joint_loop.hpp"
#include "rt_core/controllers/mnc_stage.hpp"

namespace jointrig::analysis {
namespace {

const RigProfile& profile() {
  static const RigProfile p = load_profile("default");
  return p;
}

struct Curve {
  std::vector<double> w, db;
  [[nodiscard]] double at(double omega) const {  // nearest grid point
    const auto it = std::lower_bound(w.begin(), w.end(), omega);
    return db[static_cast<std::size_t>(it - w.begin())];
  }
  // Largest |G| in dB over [lo, hi] and where.
  [[nodiscard]] std::pair<double, double> peak(double lo, double hi) const {
    double best = -1e300, where = 0.0;
    for (std::size_t i = 0; i < w.size(); ++i) {
      if (w[i] >= lo && w[i] <= hi && db[i] > best) best = db[i], where = w[i];
    }
    return {best, where};
  }
  // Largest deviation from `level` dB over [lo, hi].
  [[nodiscard]] double deviation(double level, double lo, double hi) const {
    double d = 0.0;
    for (std::size_t i = 0; i < w.size(); ++i) {
      if (w[i] >= lo && w[i] <= hi) d = std::max(d, std::abs(db[i] - level));
    }
    return d;
  }
};

Curve curve(const StateSpace& g) {
  Curve c{logspace(0.1, 1e4, 2000), {}};
  c.db = magnitude_db(FrequencyResponse(g).siso(c.w));
  return c;
}

Curve g_bf(const Diagram& controller, const PlantParams& plant) {
  return curve(drivability_matrix(joint_loop(controller, plant, 0.0)).G_bf);
}

Curve g_bf(const std::string& type) {
  return g_bf(make_controller({type, {}, {}}, profile().plant, profile().period_s).diagram(),
              profile().plant);
}

double ideal_db() {
  return 20.0 * std::log10(1.0 / profile().plant.Jl_kgm2);
}

// Fig. 2.7: with the DOB, G_bf has no steady-state term (2.10): it rises at +20 dB/decade far
// below the ideal at low frequency.
TEST(Drivability, Fig2_7_DobHasNoSteadyStateTerm) {
  const Curve c = g_bf("dob");
  EXPECT_NEAR(c.at(1.0) - c.at(0.1), 20.0, 0.1);
  EXPECT_LT(c.at(1.0), ideal_db() - 60.0);
}

// Fig. 2.10: LTC with DOB is flat at 1/J_ln in the low band and peaks near omega_a (2.28).
TEST(Drivability, Fig2_10_LtcDobFlatLowBandAndPeakAtOmegaA) {
  const Curve c = g_bf("ltc_dob");
  const double wa = profile().plant.omega_a();
  EXPECT_LT(c.deviation(ideal_db(), 0.1, 10.0), 0.2);
  const auto [peak, where] = c.peak(0.5 * wa, 2.0 * wa);
  EXPECT_GT(peak, ideal_db() + 15.0);
  EXPECT_NEAR(where / wa, 1.0, 0.06);  // the DOB's finite g_dm moves it a little above omega_a
}

// Fig. 3.3: the MNC normalises the plant to the frictionless two-inertia system: its low band
// equals that of the plant without friction (total inertia J_l + J_m R_g^2, (3.2) at s -> 0),
// while friction (no control) and the DOB pull the low band down.
TEST(Drivability, Fig3_3_MncEqualsFrictionlessPlantInTheLowBand) {
  const PlantParams& p = profile().plant;
  Diagram mnc = controller_skeleton();
  add_mnc_stage(mnc, p, 628.0, "ref");
  const Curve with_mnc = g_bf(mnc, p);
  PlantParams frictionless = p;
  frictionless.Dm_Nms_rad = 0.0;
  Diagram none = controller_skeleton();
  none.gain("iq_ref_A", 1.0, "ref");
  const Curve ideal_plant = g_bf(none, frictionless);
  const Curve with_friction = g_bf(none, p);
  const double total_db = 20.0 * std::log10(1.0 / (p.Jl_kgm2 + p.Jm_kgm2 * p.Rg * p.Rg));
  EXPECT_LT(with_mnc.deviation(total_db, 0.1, 3.0), 0.1);
  EXPECT_LT(ideal_plant.deviation(total_db, 0.1, 3.0), 0.01);
  EXPECT_LT(with_friction.at(0.1), total_db - 20.0);
  EXPECT_LT(g_bf("dob").at(0.1), total_db - 20.0);
}

// Fig. 3.5: TTC with MNC keeps the flat 1/J_ln low band of the LTC but has no omega_a peak
// ((3.27) has no vibration term): nowhere more than 3 dB above the ideal.
TEST(Drivability, Fig3_5_TtcMncHasNoOmegaAPeak) {
  const Curve ttc = g_bf("ttc_mnc");
  const Curve ltc = g_bf("ltc_dob");
  const double wa = profile().plant.omega_a();
  EXPECT_LT(ttc.deviation(ideal_db(), 0.1, 30.0), 0.5);
  EXPECT_LT(ttc.peak(0.1, 1e4).first, ideal_db() + 3.0);
  EXPECT_LT(ttc.peak(0.7 * wa, 1.3 * wa).first, ltc.peak(0.7 * wa, 1.3 * wa).first - 15.0);
}

// Fig. 4.15: errc_ltc in the non-contact phase is flat at 1/(5 J_ln) in the low band ((4.24)),
// and approaches 1/J_l at high frequency with no resonance peak.
TEST(Drivability, Fig4_15_ErrcLtcLowBandIsOneFifthOfIdeal) {
  const Curve c = g_bf("errc_ltc");
  EXPECT_LT(c.deviation(ideal_db() - 20.0 * std::log10(5.0), 0.1, 3.0), 0.1);
  EXPECT_NEAR(c.at(5000.0), ideal_db(), 0.3);
  EXPECT_LT(c.peak(0.1, 1e4).first, ideal_db() + 1.0);
}

// Fig. 5.10: force impulse control without contact: a_l / tau_l^ext constant in the low band
// (tau = J a, no spring or damper): flat within 0.1 dB below 3 rad/s.
TEST(Drivability, Fig5_10_ForceImpulseConstantLowBand) {
  const Curve c = g_bf("force_impulse");
  const double level = c.at(0.1);
  EXPECT_LT(c.deviation(level, 0.1, 3.0), 0.1);
  EXPECT_NEAR(level, ideal_db() - 20.0 * std::log10(5.0), 0.1);
}

// The other three functions of (2.7) with no control: the free two-inertia plant's
// a_m / tau_m tends to 1/J_m above the resonance, and the ideal (2.8) is as printed.
TEST(Drivability, MatrixAndIdealOfTheFreePlant) {
  const PlantParams& p = profile().plant;
  Diagram none = controller_skeleton();
  none.gain("iq_ref_A", 1.0, "ref");
  const DrivabilityMatrix m = drivability_matrix(joint_loop(none, p, 0.0));
  const IdealDrivability ideal = ideal_drivability(p);
  EXPECT_DOUBLE_EQ(ideal.G_bf, -1.0 / p.Jl_kgm2);
  EXPECT_DOUBLE_EQ(ideal.G_b, -p.Rg / p.Jl_kgm2);
  EXPECT_DOUBLE_EQ(ideal.G_f, 1.0 / (p.Jm_kgm2 * p.Rg));
  EXPECT_DOUBLE_EQ(ideal.G_fb, 1.0 / p.Jm_kgm2);
  const FrequencyResponse fb(m.G_fb);
  EXPECT_NEAR(std::abs(fb.siso_at(1e5)) * p.Jm_kgm2, 1.0, 1e-2);
  // Reciprocity of the passive plant (symmetric stiffness and damping in theta_m, theta_l):
  // a_m / (-tau_l^ext) = a_l / tau_m, i.e. G_b = -G_f (tau_l^ext opposes the load).
  const FrequencyResponse f(m.G_f), b(m.G_b);
  for (const double w : {10.0, 300.0, 3000.0}) {
    EXPECT_LT(std::abs(b.siso_at(w) + f.siso_at(w)), 1e-9 * std::abs(b.siso_at(w)));
  }
}

}  // namespace
}  // namespace jointrig::analysis
