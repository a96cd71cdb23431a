#include "rt_core/design/design_ttc.hpp"

#include <gtest/gtest.h>

#include <cmath>

#include "rigs/profile/profile.hpp"
#include "rt_core/controllers/controller.hpp"

namespace jointrig {
namespace {

PlantParams nominal() {
  return load_profile("default").plant;
}

// Table 3.2 on the default profile with g_ts = 350 rad/s (poles 350, 350, 350): K_it = 50.06 and
// f_s = 15.42 within 1 %. K_pt is what (3.20) gives, about 0.294; the table's 0.030 is a
// misprint (rt_core/MISPRINTS.md).
TEST(DesignTtc, ReproducesTable32) {
  const PlantParams p = nominal();
  const Design d = design_controller({"ttc_mnc", {}, {350.0, 350.0, 350.0}}, p);
  EXPECT_NEAR(d.gain("K_i1"), 50.06, 0.01 * 50.06);
  EXPECT_NEAR(d.gain("f_s"), 15.42, 0.01 * 15.42);
  // (3.20) written out here: J_m R_g / (K_s K_t) (3 P^2 - K_s / J_l - K_s / (J_m R_g^2)).
  const double k = p.Jm_kgm2 * p.Rg / (p.Ks_Nm_rad * p.Kt_Nm_A);
  const double kpt =
      k * (3.0 * 350.0 * 350.0 - p.Ks_Nm_rad / p.Jl_kgm2 - p.Ks_Nm_rad / (p.Jm_kgm2 * p.Rg * p.Rg));
  EXPECT_NEAR(d.gain("K_pt"), kpt, 1e-12 * kpt);
  EXPECT_NEAR(d.gain("K_pt"), 0.294, 0.005);
  EXPECT_GT(d.gain("K_pt") / 0.030, 9.0);  // not the printed value
  EXPECT_DOUBLE_EQ(d.gain("g_dl_rad_s"), 350.0);
  EXPECT_DOUBLE_EQ(d.gain("g_dm_rad_s"), 628.0);
  // Without poles the default is Table 3.2's g_ts = 350 rad/s.
  EXPECT_DOUBLE_EQ(design_controller({"ttc_mnc", {}, {}}, p).gain("K_i1"), d.gain("K_i1"));
}

// The printed K_pt = 0.030 with the printed K_it and f_s would not place the poles at 350 rad/s:
// s^3 + d_2 s^2 + d_1 s + d_0 of (3.15)-(3.17) then has a lightly damped pair (zeta ~ 0.24),
// while (3.20)'s value keeps every pole within 15 % of 350 rad/s, well damped (the printed K_it and
// f_s are rounded, which splits the triple root).
TEST(DesignTtc, PrintedKptWouldNotPlaceThePoles) {
  const PlantParams p = nominal();
  const double jm = p.Jm_kgm2, jl = p.Jl_kgm2, ks = p.Ks_Nm_rad, rg = p.Rg, kt = p.Kt_Nm_A;
  auto poles = [&](double kpt) {
    const double d2 = kt * 15.42 / (jm * rg);
    const double d1 = ks * kt * kpt / (jm * rg) + ks / jl + ks / (jm * rg * rg);
    const double d0 = ks * kt * 50.06 / (jm * rg);
    Eigen::Matrix3d companion;
    companion << 0, 1, 0, 0, 0, 1, -d0, -d1, -d2;
    return Eigen::EigenSolver<Eigen::Matrix3d>(companion, false).eigenvalues();
  };
  double min_zeta = 1.0;
  for (const auto& z : poles(0.030)) min_zeta = std::min(min_zeta, -z.real() / std::abs(z));
  EXPECT_LT(min_zeta, 0.3);
  for (const auto& z : poles(design_ttc_ip(p, {350, 350, 350}).K_pt)) {
    EXPECT_NEAR(std::abs(z), 350.0, 0.15 * 350.0);
    EXPECT_GT(-z.real() / std::abs(z), 0.99);
  }
}

// (3.18)-(3.21) for distinct poles: the characteristic polynomial of (3.15)-(3.17) is the product.
TEST(DesignTtc, IpPlacesDistinctPoles) {
  const PlantParams p = nominal();
  const std::vector<double> poles{150.0, 420.0, 1000.0};
  const TtcIpDesign g = design_ttc_ip(p, poles);
  const double jm = p.Jm_kgm2, jl = p.Jl_kgm2, ks = p.Ks_Nm_rad, rg = p.Rg, kt = p.Kt_Nm_A;
  const double d2 = kt * g.f_s / (jm * rg);
  const double d1 = ks * kt * g.K_pt / (jm * rg) + ks / jl + ks / (jm * rg * rg);
  const double d0 = ks * kt * g.K_i1 / (jm * rg);
  EXPECT_NEAR(d2, 150.0 + 420.0 + 1000.0, 1e-12 * d2);
  EXPECT_NEAR(d1, 150.0 * 420.0 + 420.0 * 1000.0 + 1000.0 * 150.0, 1e-12 * d1);
  EXPECT_NEAR(d0, 150.0 * 420.0 * 1000.0, 1e-12 * d0);
}

// (A.5)-(A.9): the coefficients of (A.3) with the designed gains are those of the product.
TEST(DesignTtc, PidPlacesFourPoles) {
  const PlantParams p = nominal();
  const std::vector<double> poles{200.0, 300.0, 400.0, 500.0};
  const TtcPidDesign g = design_ttc_pid(p, poles);
  const double c = p.Ks_Nm_rad * p.Kt_Nm_A / (p.Jm_kgm2 * p.Rg);
  const double wr2 = p.Ks_Nm_rad * (1.0 / (p.Jm_kgm2 * p.Rg * p.Rg) + 1.0 / p.Jl_kgm2);
  const double gp = g.g_pd_rad_s;
  EXPECT_NEAR(gp, 1400.0, 1e-12);  // g_t3
  EXPECT_NEAR(c * g.K_p + c * g.K_d * gp + wr2,
              200.0 * 300 + 200.0 * 400 + 200.0 * 500 + 300.0 * 400 + 300.0 * 500 + 400.0 * 500,
              1e-9 * 7e5);  // g_t2
  EXPECT_NEAR(c * g.K_p * gp + c * g.K_i + gp * wr2,
              200.0 * 300 * 400 + 200.0 * 300 * 500 + 200.0 * 400 * 500 + 300.0 * 400 * 500,
              1e-9 * 1.5e8);                                            // g_t1
  EXPECT_NEAR(c * g.K_i * gp, 200.0 * 300 * 400 * 500, 1e-9 * 1.2e10);  // g_t0
  // Appendix A.2's setting, all four poles at 350 rad/s: g_pd = 1400 rad/s.
  const Design d = design_controller({"ttc_pid", {}, {}}, p);
  EXPECT_DOUBLE_EQ(d.gain("g_pd_rad_s"), 1400.0);
}

TEST(DesignTtc, BadPolesAreRejectedNamingPoles) {
  const PlantParams p = nominal();
  const std::vector<std::pair<std::string, std::vector<double>>> cases = {
      {"ttc_mnc", {350.0, 350.0}},
      {"ttc_mnc", {350.0, 350.0, 350.0, 350.0}},
      {"ttc_mnc", {350.0, -350.0, 350.0}},
      {"ttc_mnc", {350.0, 0.0, 350.0}},
      {"ttc_mnc", {350.0, NAN, 350.0}},
      {"ttc_mnc", {350.0, INFINITY, 350.0}},
      {"ttc_pid", {350.0, 350.0, 350.0}},
      {"ttc_pid", {350.0, 350.0, 350.0, -1.0}},
      {"rrc_ltc", {350.0}},
      {"ltc_dob", {350.0}},
      {"none", {350.0}},
      {"dob", {350.0, 350.0, 350.0}},
      {"errc_ltc", {350.0, 350.0, 350.0}},
      {"force_impulse", {350.0}},
      {"force_impulse_ltc", {350.0}},
      {"velocity_pi", {350.0, 350.0}},
  };
  for (const auto& [type, poles] : cases) {
    try {
      (void)make_controller({type, {}, poles}, p, 125e-6);
      ADD_FAILURE() << type << " accepted bad poles";
    } catch (const std::invalid_argument& e) {
      EXPECT_NE(std::string(e.what()).find("poles"), std::string::npos) << e.what();
    }
  }
}

// ttc_pid's default, four poles at 350 rad/s, gives a negative K_p, and that is what (A.7) says:
// with all four poles at P, g_t = (4P, 6P^2, 4P^3, P^4) and (A.6)-(A.7) reduce to
//   K_p = J_mn R_g (15 P^2 - 16 omega_r^2) / (16 K_sn K_tn),
// negative below P = sqrt(16/15) omega_r = 351.8 rad/s; 350 rad/s gives -1.352e-3 A/(N m).
// g_ts_rad_s is the geometric mean of the poles, g_t0^(1/n) (the common pole when all are equal).
TEST(DesignTtc, PidDefaultKpIsNegativeByA7) {
  const PlantParams p = nominal();
  const double wr2 = p.Ks_Nm_rad / p.Jl_kgm2 + p.Ks_Nm_rad / (p.Jm_kgm2 * p.Rg * p.Rg);
  const double k = p.Jm_kgm2 * p.Rg / (p.Ks_Nm_rad * p.Kt_Nm_A);
  for (const double pole : {300.0, 350.0, 351.0, 352.0, 400.0}) {
    const TtcPidDesign g = design_ttc_pid(p, {pole, pole, pole, pole});
    const double kp = k * (15.0 * pole * pole - 16.0 * wr2) / 16.0;
    EXPECT_NEAR(g.K_p, kp, 1e-9 * std::abs(g.K_i)) << pole;
    EXPECT_EQ(g.K_p < 0.0, pole < std::sqrt(16.0 / 15.0) * std::sqrt(wr2)) << pole;
  }
  const Design d = design_controller({"ttc_pid", {}, {}}, p);
  EXPECT_NEAR(d.gain("K_p"), -1.352e-3, 0.001e-3);
  ASSERT_EQ(d.frequencies.at(0).first, "g_ts_rad_s");
  EXPECT_NEAR(d.frequencies.at(0).second, 350.0, 1e-9);
  const Design mixed = design_controller({"ttc_pid", {}, {200.0, 300.0, 400.0, 500.0}}, p);
  const Design mnc = design_controller({"ttc_mnc", {}, {200.0, 300.0, 450.0}}, p);
  EXPECT_EQ(mixed.frequencies.at(0).first, "g_ts_rad_s");
  EXPECT_NEAR(mixed.frequencies.at(0).second, std::pow(200.0 * 300.0 * 400.0 * 500.0, 0.25), 1e-9);
  EXPECT_NEAR(mnc.frequencies.at(0).second, std::cbrt(200.0 * 300.0 * 450.0), 1e-9);
}

TEST(DesignTtc, UnknownOptionIsNamed) {
  const PlantParams p = nominal();
  for (const char* type : {"ttc_mnc", "ttc_pid", "rrc_ltc", "ltc_dob"}) {
    try {
      (void)design_controller({type, {{"g_bogus_rad_s", 1.0}}, {}}, p);
      ADD_FAILURE() << type;
    } catch (const std::invalid_argument& e) {
      EXPECT_NE(std::string(e.what()).find("g_bogus_rad_s"), std::string::npos) << e.what();
    }
  }
  EXPECT_THROW((void)design_controller({"ttc_mnc", {{"g_dl_rad_s", -1.0}}, {}}, p),
               std::invalid_argument);
}

}  // namespace
}  // namespace jointrig
