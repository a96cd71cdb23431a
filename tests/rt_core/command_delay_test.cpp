// The rig's command delay z^-N in the linear analysis (Diagram::delay, close_loop, joint_loop):
// held to an independent discrete model of the same loop, and to the figures of issue 13 for the
// seed's gains on the default plant at 1 ms.

#include <gtest/gtest.h>

#include <cmath>
#include <complex>
#include <numbers>

#include "rigs/profile/profile.hpp"
#include "rt_core/analysis/frequency_response.hpp"
#include "rt_core/analysis/joint_loop.hpp"
#include "rt_core/analysis/loop_cut.hpp"
#include "rt_core/analysis/stability.hpp"
#include "rt_core/controllers/controller.hpp"
#include "rt_core/linear/plant_model.hpp"

namespace jointrig {
namespace {

using analysis::JointLoopOptions;

constexpr double kTs = 1e-3;

double max_abs_z(const StateSpace& sys) {
  double worst = 0.0;
  for (const auto& z : sys.poles()) worst = std::max(worst, std::abs(z));
  return worst;
}

StateSpace delayed_loop(const std::string& controller, double ke_ratio, int delay) {
  const RigProfile p = load_profile("default");
  JointLoopOptions o;
  o.ke_ratio = ke_ratio;
  o.delay_periods = delay;
  return analysis::joint_loop({controller, {}, {}}, p.plant, kTs, o).linear_model(kTs);
}

TEST(CommandDelay, DelayBlockIsAShiftOfWholeSamples) {
  Diagram d;
  d.input("u");
  d.delay("y", 3, "u");
  d.output("y");
  const StateSpace sys = d.linear_model(0.01);
  ASSERT_EQ(sys.states(), 3);
  // Impulse response: 0, 0, 0, 1, 0, ...
  Eigen::VectorXd x = Eigen::VectorXd::Zero(3);
  for (int k = 0; k < 6; ++k) {
    const double u = k == 0 ? 1.0 : 0.0;
    const double y = (sys.C * x + sys.D * u)(0);
    EXPECT_EQ(y, k == 3 ? 1.0 : 0.0) << "k = " << k;
    x = sys.A * x + sys.B * u;
  }
  EXPECT_THROW((void)d.linear_model(0.0), std::invalid_argument);
  Diagram bad;
  bad.input("u");
  EXPECT_THROW(bad.delay("y", 0, "u"), std::invalid_argument);
}

// Cut at the plant's input, the delayed loop is the undelayed one times z^-N, at every frequency.
TEST(CommandDelay, LoopAtThePlantInputIsTheUndelayedOneTimesZToTheMinusN) {
  const RigProfile p = load_profile("default");
  for (const char* c : {"rrc_ltc", "ttc_mnc", "errc_ltc", "ltc_dob"}) {
    for (const int n : {1, 2}) {
      JointLoopOptions o0;
      JointLoopOptions on;
      on.delay_periods = n;
      const StateSpace l0 =
          analysis::open_loop(analysis::joint_loop({c, {}, {}}, p.plant, kTs, o0), "iq_ref_A", kTs);
      const StateSpace ln =
          analysis::open_loop(analysis::joint_loop({c, {}, {}}, p.plant, kTs, on), "iq_ref_A", kTs);
      EXPECT_EQ(ln.states(), l0.states() + n);
      for (const double w : analysis::logspace(1.0, 0.99 * std::numbers::pi / kTs, 24)) {
        const std::complex<double> h0 = l0.frequency_response(w)(0, 0);
        const std::complex<double> hn = ln.frequency_response(w)(0, 0);
        const std::complex<double> expected = h0 * std::polar(1.0, -w * n * kTs);
        EXPECT_NEAR(std::abs(hn - expected), 0.0, 1e-7 * std::max(1.0, std::abs(h0)))
            << c << ", N = " << n << ", w = " << w;
      }
    }
  }
}

// An independent discrete model: the plant and the controller each discretised on their own
// (ZOH at Ts), wired by hand with the delay's shift register between them; its poles are those of
// the joint loop.
StateSpace hand_built_loop(const ControllerSpec& spec, const PlantParams& plant, double ke, int n) {
  PlantModelOptions po;
  po.Ke_Nm_rad = ke;
  const StateSpace pd = discretize_zoh(two_inertia_model(plant, po), kTs);
  const Controller c = make_controller(spec, plant, kTs);
  const StateSpace kd = c.diagram().linear_model(kTs);  // inputs: kControllerInputs
  const Eigen::Index np = pd.states();
  const Eigen::Index nk = kd.states();
  const Eigen::Index nu = kd.inputs();
  // Controller input i from plant output of the same name (the reference is held at zero).
  Eigen::MatrixXd sel = Eigen::MatrixXd::Zero(nu, pd.outputs());
  for (Eigen::Index i = 0; i < nu; ++i) {
    const auto name = kControllerInputs[static_cast<std::size_t>(i)];
    for (std::size_t j = 0; j < kPlantOutputs.size(); ++j) {
      if (kPlantOutputs[j] == name) sel(i, static_cast<Eigen::Index>(j)) = 1.0;
    }
  }
  // States [x_p; x_k; d_1 .. d_n], d_i = the controller's command i periods ago; the plant's
  // current reference is d_n.
  const Eigen::Index nx = np + nk + n;
  Eigen::MatrixXd a = Eigen::MatrixXd::Zero(nx, nx);
  const Eigen::VectorXd bp = pd.B.col(0);  // from i_q^ref
  const Eigen::VectorXd dp = pd.D.col(0);
  // Plant outputs y_p = C_p x_p + d_p d_n; controller inputs u_k = S y_p.
  Eigen::MatrixXd uk_x = Eigen::MatrixXd::Zero(nu, nx);
  uk_x.leftCols(np) = sel * pd.C;
  uk_x.col(nx - 1) += sel * dp;
  Eigen::MatrixXd cmd = Eigen::MatrixXd::Zero(1, nx);  // the controller's command
  cmd.middleCols(np, nk) = kd.C;
  cmd += kd.D * uk_x;
  a.topLeftCorner(np, np) = pd.A;
  a.block(0, nx - 1, np, 1) = bp;
  a.middleRows(np, nk) = kd.B * uk_x;
  a.block(np, np, nk, nk) += kd.A;
  a.row(np + nk) = cmd;
  for (int i = 1; i < n; ++i) a(np + nk + i, np + nk + i - 1) = 1.0;
  return {a, Eigen::MatrixXd::Zero(nx, 1), Eigen::MatrixXd::Zero(1, nx),
          Eigen::MatrixXd::Zero(1, 1), kTs};
}

TEST(CommandDelay, PolesAgreeWithAnIndependentDiscreteModel) {
  const RigProfile p = load_profile("default");
  for (const char* c : {"rrc_ltc", "ttc_mnc", "errc_ltc", "ttc_pid", "ltc_dob"}) {
    for (const int n : {1, 2}) {
      for (const double ratio : {0.5, 1.0, 4.0}) {
        const double mine = max_abs_z(delayed_loop(c, ratio, n));
        const double theirs =
            max_abs_z(hand_built_loop({c, {}, {}}, p.plant, ratio * p.plant.Ke_Nm_rad, n));
        EXPECT_NEAR(mine, theirs, 1e-9) << c << ", N = " << n << ", K_e/K_en = " << ratio;
      }
    }
  }
}

// Issue 13: at 1 ms without delay ttc_mnc is already unstable, max |z| = 1.028.
TEST(CommandDelay, SeedTtcMncAtOneMillisecondIsUnstableWithoutDelay) {
  const double z = max_abs_z(delayed_loop("ttc_mnc", 1.0, 0));
  EXPECT_NEAR(z, 1.028, 0.0005);
}

// Issue 13: with one period of delay, the seed's ttc_mnc, rrc_ltc and errc_ltc are unstable at
// every K_e (a scan by factors of 2 over 1e-4 ... 1e4 K_en finds no stable ratio).
TEST(CommandDelay, SeedLoopsAtOneMillisecondWithOnePeriodOfDelayAreUnstableAtEveryKe) {
  for (const char* c : {"ttc_mnc", "rrc_ltc", "errc_ltc"}) {
    const auto stable_at = [&](double r) {
      return analysis::pole_report(delayed_loop(c, r, 1)).stable;
    };
    const analysis::KeBoundary b = analysis::ke_boundary(stable_at, 1e-4, 1e4);
    EXPECT_FALSE(b.anchor.has_value())
        << c << " stable at K_e = " << b.anchor.value_or(0) << " K_en";
    EXPECT_FALSE(b.nominal_stable) << c;
    EXPECT_GT(max_abs_z(delayed_loop(c, 1.0, 1)), 1.0) << c;
  }
}

}  // namespace
}  // namespace jointrig
