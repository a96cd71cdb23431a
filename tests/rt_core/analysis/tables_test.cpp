// The linear analysis of the controllers that the tick runs, against the dissertation's tables:
// margins (Tables 2.1, 4.2), small-gain robustness (Figs. 2.18, 4.17) and the K_e range over
// which the ERRC stays stable (Section 4.5).

#include <gtest/gtest.h>

#include <complex>
#include <numbers>

#include "rigs/profile/profile.hpp"
#include "rt_core/analysis/frequency_response.hpp"
#include "rt_core/analysis/joint_loop.hpp"
#include "rt_core/analysis/loop_cut.hpp"
#include "rt_core/analysis/margins.hpp"
#include "rt_core/analysis/robustness.hpp"
#include "rt_core/analysis/stability.hpp"

namespace jointrig::analysis {
namespace {

using cd = std::complex<double>;

const RigProfile& profile() {
  static const RigProfile p = load_profile("default");
  return p;
}

Diagram loop(const ControllerSpec& spec, double ke_ratio) {
  JointLoopOptions o;
  o.ke_ratio = ke_ratio;
  return joint_loop(spec, profile().plant, profile().period_s, o);
}

StateSpace open(const ControllerSpec& spec, double ke_ratio) {
  return open_loop(loop(spec, ke_ratio), kLoopFeedback);
}

bool stable(const ControllerSpec& spec, double ke_ratio) {
  return pole_report(loop(spec, ke_ratio).linear_model()).stable;
}

struct Row {
  double ke_ratio, gm_dB, pm_deg;
  std::size_t phase_crossovers, gain_crossovers;  // counted over 1 ... 1e5 rad/s
};

// Table 2.1 and Table 4.2 as printed, with the number of crossovers of each loop: rrc_ltc has
// one phase crossover, and from 5.0 K_en three gain crossovers (the resonance lifts |L| above
// 0 dB again); errc_ltc has two phase crossovers (just below omega_ae and near 1150 rad/s; the
// phase jump at its undamped zeros +-j omega_ae is none) and one gain crossover.
constexpr Row kTable2_1[] = {{0.5, 12.249, 52.796, 1, 1}, {1.0, 11.789, 66.937, 1, 1},
                             {2.0, 10.647, 76.301, 1, 1}, {3.0, 9.032, 79.585, 1, 1},
                             {4.0, 6.469, 81.227, 1, 1},  {5.0, 1.217, 82.209, 1, 3},
                             {5.5, -5.508, 82.565, 1, 3}};
constexpr Row kTable4_2[] = {{0.5, 52.339, 61.594, 2, 1}, {1.0, 46.700, 72.670, 2, 1},
                             {2.0, 41.465, 79.369, 2, 1}, {3.0, 38.748, 81.708, 2, 1},
                             {4.0, 37.063, 82.888, 2, 1}, {5.0, 35.937, 83.597, 2, 1},
                             {5.5, 35.511, 83.856, 2, 1}};

void expect_crossover_counts(const LoopMargins& m, const Row& row, const char* what) {
  EXPECT_EQ(m.phase_crossovers.size(), row.phase_crossovers) << what << " " << row.ke_ratio;
  EXPECT_EQ(m.gain_crossovers.size(), row.gain_crossovers) << what << " " << row.ke_ratio;
}

void expect_table(const ControllerSpec& spec, std::span<const Row> table) {
  const auto grid = logspace(1.0, 1e5, 1000);
  for (const Row& row : table) {
    const LoopMargins m = margins(open(spec, row.ke_ratio), grid);
    ASSERT_TRUE(m.gain_margin && m.phase_margin) << row.ke_ratio;
    EXPECT_NEAR(m.gain_margin->margin, row.gm_dB, 0.3) << "K_e = " << row.ke_ratio << " K_en";
    EXPECT_NEAR(m.phase_margin->margin, row.pm_deg, 1.0) << "K_e = " << row.ke_ratio << " K_en";
    expect_crossover_counts(m, row, "continuous");
    // The sign of the gain margin is the closed loop's stability (one phase crossover here).
    EXPECT_EQ(stable(spec, row.ke_ratio), m.gain_margin->margin > 0.0) << row.ke_ratio;
  }
}

// Table 2.1: rrc_ltc with its designed gains (binomial, Table 2.2) on the default profile, cut at
// "loop_feedback" (the open loop (2.52)). At 5.5 K_en the gain margin is negative and the loop
// unstable.
TEST(Table2_1, RrcLtcMarginsUnderKeVariation) {
  const ControllerSpec spec{"rrc_ltc", {}, {}};
  expect_table(spec, kTable2_1);
  EXPECT_EQ(open(spec, 1.0).states(), 5 + 1);  // (2.52) is 5th order; the MNC adds its state
  // At 5.0 and 5.5 K_en a resonance lifts |L| above 0 dB again: three gain crossovers, and the
  // table's phase margin is the first one's.
  const LoopMargins m = margins(open(spec, 5.0), logspace(1.0, 1e5, 1000));
  EXPECT_EQ(m.gain_crossovers.size(), 3u);
  EXPECT_LT(m.smallest_phase_margin->margin, 0.0);
}

// Table 4.2: errc_ltc with its full 10th-order loop (FPIDO, PI velocity control, LVOB, I-P),
// with the bandwidths of Table 4.3. The table's gain margin is that of the lowest phase
// crossover, just below omega_ae; a higher one (near 1150 rad/s) has about 35 dB.
TEST(Table4_2, ErrcLtcMarginsUnderKeVariation) {
  const ControllerSpec spec{"errc_ltc", {}, {}};
  const Design d = design_controller(spec, profile().plant);
  EXPECT_DOUBLE_EQ(d.gain("g_wl_rad_s"), 628.0);
  EXPECT_DOUBLE_EQ(d.gain("g_dm_rad_s"), 628.0);
  EXPECT_DOUBLE_EQ(d.gain("omega_n_rad_s"), 1000.0);
  EXPECT_NEAR(d.gain("beta"), 0.824, 0.001);
  EXPECT_NEAR(d.gain("Kp"), 2.493, 0.001);
  EXPECT_NEAR(d.gain("Ki"), 80.541, 0.01);
  EXPECT_EQ(open(spec, 1.0).states(), 10);  // (4.25)
  const auto grid = logspace(1.0, 1e5, 1000);
  for (const Row& row : kTable4_2) {
    const LoopMargins m = margins(open(spec, row.ke_ratio), grid);
    ASSERT_TRUE(m.gain_margin && m.phase_margin) << row.ke_ratio;
    EXPECT_NEAR(m.gain_margin->margin, row.gm_dB, 0.3) << "K_e = " << row.ke_ratio << " K_en";
    EXPECT_NEAR(m.phase_margin->margin, row.pm_deg, 1.0) << "K_e = " << row.ke_ratio << " K_en";
    EXPECT_LT(m.gain_margin->omega_rad_s, std::sqrt(row.ke_ratio) * profile().plant.omega_ae());
    EXPECT_GT(m.smallest_gain_margin->margin, 30.0);
    expect_crossover_counts(m, row, "continuous");
    for (const auto& c : m.phase_crossovers) {
      EXPECT_GT(
          std::abs(c.omega_rad_s / (std::sqrt(row.ke_ratio) * profile().plant.omega_ae()) - 1.0),
          1e-3)
          << "a crossover at the phase jump of +-j omega_ae, K_e = " << row.ke_ratio << " K_en";
    }
    // The ZOH-discretised loop has its zeros on the unit circle at exp(+-j omega_ae Ts) too.
    const LoopMargins md =
        margins(open_loop(loop(spec, row.ke_ratio), kLoopFeedback, profile().period_s),
                logspace(1.0, 0.9 * std::numbers::pi / profile().period_s, 1000));
    expect_crossover_counts(md, row, "discrete");
    EXPECT_TRUE(stable(spec, row.ke_ratio));
  }
}

// Section 4.5 / Fig. 4.20 claim stability (experimentally, no margins are given) from 0.014 to
// 394.8 K_en, with the nominal stiffnesses of the experiments (K_en = 13000, 200, 20 N m/rad)
// besides the profile's. That is asserted at every case. The margins are this analysis' own
// figures, asserted with slack rather than at their minima: the smallest gain margin of all
// cases is 20.0 dB (K_en = 200 at 39.48 K_en, near 184 rad/s), asserted > 15 dB; the phase
// margin is smallest at the soft end, 12.1 deg at 0.014 K_en, asserted > 10 deg. "Large
// margins" do not hold towards a free load: the phase margin keeps falling as K_e -> 0
// (3.2 deg at 1e-3 K_en, 1.0 deg at 1e-4 K_en), though the loop stays stable.
TEST(ErrcLtcKeRange, StableFrom0_014To394_8KenAsFig4_20) {
  const auto grid = logspace(0.1, 1e6, 1500);
  const struct {
    double ken, ratio;
  } cases[] = {{2592.0, 0.014}, {2592.0, 0.5},    {2592.0, 5.5},  {2592.0, 39.48},
               {2592.0, 394.8}, {13000.0, 0.014}, {200.0, 39.48}, {20.0, 394.8}};
  for (const auto& c : cases) {
    const ControllerSpec spec{"errc_ltc", {{"Ken_Nm_rad", c.ken}}, {}};
    EXPECT_TRUE(stable(spec, c.ratio)) << c.ken << " x " << c.ratio;
    const LoopMargins m = margins(open(spec, c.ratio), grid);
    ASSERT_TRUE(m.smallest_gain_margin && m.phase_margin);
    EXPECT_GT(m.smallest_gain_margin->margin, 15.0) << c.ken << " x " << c.ratio;
    EXPECT_GT(m.smallest_phase_margin->margin, 10.0) << c.ken << " x " << c.ratio;
  }
  // Towards a free load the phase margin falls below 5 deg, lower the softer the environment,
  // while the loop stays stable.
  const ControllerSpec spec{"errc_ltc", {}, {}};
  const auto pm = [&](double ratio) {
    return margins(open(spec, ratio), grid).smallest_phase_margin->margin;
  };
  EXPECT_LT(pm(1e-3), 5.0);
  EXPECT_LT(pm(1e-4), pm(1e-3));
  EXPECT_LT(pm(1e-3), pm(0.014));
  EXPECT_TRUE(stable(spec, 1e-3));
  EXPECT_TRUE(stable(spec, 1e-4));
}

// K_e boundary by bisection: rrc_ltc loses stability between 5.0 and 5.5 K_en (Table 2.1,
// Fig. 2.20); errc_ltc has none in 1e-4 ... 1e4 K_en.
TEST(KeBoundary, RrcLtcBetween5And5_5ErrcNone) {
  const KeBoundary rrc = ke_boundary(
      [](double r) {
        return stable({"rrc_ltc", {}, {}}, r);
      },
      1e-4, 1e4, 1e-6);
  ASSERT_TRUE(rrc.upper);
  EXPECT_GT(*rrc.upper, 5.0);
  EXPECT_LT(*rrc.upper, 5.5);
  const KeBoundary errc = ke_boundary(
      [](double r) {
        return stable({"errc_ltc", {}, {}}, r);
      },
      1e-4, 1e4, 1e-6);
  EXPECT_FALSE(errc.upper);
  EXPECT_FALSE(errc.lower);
}

// Small gain (2.58)-(2.64), (4.47)-(4.49): |T| < |Delta^-1| fails for rrc_ltc at 5.5 K_en
// (Fig. 2.18) and holds for errc_ltc over the sweep of Table 4.2 (Fig. 4.17).
TEST(SmallGainTheorem, FailsForRrcAt5_5HoldsForErrcOverTheSweep) {
  const auto grid = logspace(1.0, 1e5, 1000);
  const ControllerSpec rrc{"rrc_ltc", {}, {}};
  const SmallGain r = small_gain(open(rrc, 1.0), open(rrc, 5.5), grid);
  EXPECT_FALSE(r.holds);
  EXPECT_GT(r.worst_ratio, 1.0);
  EXPECT_TRUE(small_gain(open(rrc, 1.0), open(rrc, 2.0), grid).holds);
  const ControllerSpec errc{"errc_ltc", {}, {}};
  const StateSpace nominal = open(errc, 1.0);
  for (const Row& row : kTable4_2) {
    const SmallGain e = small_gain(nominal, open(errc, row.ke_ratio), grid);
    EXPECT_TRUE(e.holds) << row.ke_ratio;
    EXPECT_LT(e.worst_ratio, 0.5) << row.ke_ratio;
  }
}

// The small-gain verdict and the peak of |T Delta| do not depend on the grid's density: the same
// (to a relative 1e-6 in the peak, 1e-4 in its frequency) for 20 ... 5000 points over 1 ... 1e5
// rad/s, continuous and discrete at the profile's period (up to 0.9 times Nyquist).
TEST(SmallGainTheorem, VerdictAndPeakIndependentOfTheGrid) {
  const double nyquist = std::numbers::pi / profile().period_s;
  for (const double period : {0.0, profile().period_s}) {
    const double w_max = period > 0.0 ? 0.9 * nyquist : 1e5;
    const struct {
      const char* type;
      double ke_ratio;
      bool holds;
    } cases[] = {{"rrc_ltc", 5.5, false}, {"errc_ltc", 5.5, true}, {"errc_ltc", 0.5, true}};
    for (const auto& c : cases) {
      const ControllerSpec spec{c.type, {}, {}};
      const StateSpace nominal = open_loop(loop(spec, 1.0), kLoopFeedback, period);
      const StateSpace perturbed = open_loop(loop(spec, c.ke_ratio), kLoopFeedback, period);
      const SmallGain ref = small_gain(nominal, perturbed, logspace(1.0, w_max, 5000));
      EXPECT_EQ(ref.holds, c.holds) << c.type << " Ts = " << period;
      for (const int points : {20, 50, 100, 1000}) {
        const SmallGain g = small_gain(nominal, perturbed, logspace(1.0, w_max, points));
        EXPECT_EQ(g.holds, c.holds) << c.type << " " << points << " points, Ts = " << period;
        EXPECT_NEAR(g.worst_ratio, ref.worst_ratio, 1e-6 * ref.worst_ratio)
            << c.type << " " << points << " points, Ts = " << period;
        EXPECT_NEAR(g.worst_omega_rad_s, ref.worst_omega_rad_s, 1e-4 * ref.worst_omega_rad_s)
            << c.type << " " << points << " points, Ts = " << period;
      }
      // The peak is |T Delta| at its frequency, computed from the two loops directly.
      const cd ln = FrequencyResponse(nominal).siso_at(ref.worst_omega_rad_s);
      const cd lp = FrequencyResponse(perturbed).siso_at(ref.worst_omega_rad_s);
      EXPECT_NEAR(std::abs(ln / (1.0 + ln) * (lp - ln) / ln), ref.worst_ratio,
                  1e-6 * ref.worst_ratio);
    }
  }
}

}  // namespace
}  // namespace jointrig::analysis

namespace jointrig::analysis {
namespace {

// The current loop lag (PlantModelOptions::current_bandwidth_rad_s, --current-bandwidth): the
// whole plant sees i_q = w_c / (s + w_c) i_q^ref, so the loop of errc_ltc cut at the plant input
// is the loop without the lag times w_c / (s + w_c), at every frequency (to 1e-6 relative).
TEST(CurrentLoopLag, LoopCutAtThePlantInputIsMultipliedByTheLag) {
  const double wc = 3000.0;
  JointLoopOptions with;
  with.model.current_bandwidth_rad_s = wc;
  const ControllerSpec spec{"errc_ltc", {}, {}};
  const StateSpace l0 = open_loop(loop(spec, 1.0), "iq_ref_A");
  const StateSpace l1 =
      open_loop(joint_loop(spec, profile().plant, profile().period_s, with), "iq_ref_A");
  EXPECT_EQ(l1.states(), l0.states() + 1);
  const FrequencyResponse f0(l0), f1(l1);
  for (const double w : logspace(1.0, 1e4, 24)) {
    const cd expected = f0.siso_at(w) * wc / (cd(0.0, w) + wc);
    EXPECT_LT(std::abs(f1.siso_at(w) - expected), 1e-6 * std::abs(expected)) << w << " rad/s";
  }
}

}  // namespace
}  // namespace jointrig::analysis
