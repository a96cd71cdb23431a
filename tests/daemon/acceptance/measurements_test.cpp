// Issue 14's "done when" for the measurements: on the OfflineExecutor with the default profile,
// the nominal joint's measurements are within the proposed limits (daemon/acceptance/tests/
// README.md, the same table as kLimits below) and its identified model matches [sim.plant]; each
// of the five seeded defects moves the measurements it should out of their limits and leaves
// every other one within them.
#include <gtest/gtest.h>

#include <boost/json.hpp>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <map>
#include <numbers>
#include <set>
#include <sstream>
#include <string>

#include "daemon/acceptance/acceptance_test.hpp"
#include "daemon/acceptance/identified_model.hpp"
#include "daemon/engine/experiment_run.hpp"
#include "daemon/plan/expectations.hpp"
#include "daemon/plan/plan.hpp"
#include "rigs/profile/profile.hpp"

namespace jointrig::acceptance {
namespace {

struct Limit {
  double low;
  double high;
};

// The proposed limits of daemon/acceptance/tests/README.md (for the default profile's joint).
const std::map<std::string, Limit>& limits() {
  static const std::map<std::string, Limit> l = {
      {"torque_zero_Nm", {-0.1, 0.1}},
      {"torque_noise_rms_Nm", {0.0, 0.03}},
      {"current_zero_A", {-0.05, 0.05}},
      {"kt_Nm_A", {0.4655, 0.5145}},
      {"kt_deviation_pct", {-5.0, 5.0}},
      {"kt_nonlinearity_pct", {0.0, 2.0}},
      {"starting_torque_Nm", {0.0075, 0.013}},
      {"backdriving_torque_Nm", {0.38, 0.64}},
      {"coulomb_Nm", {0.008, 0.012}},
      {"viscous_Nms_rad", {7.84e-4, 1.176e-3}},
      {"stribeck_Nm", {-0.002, 0.002}},
      {"running_torque_Nm", {0.07, 0.106}},
      {"stiffness_k1_Nm_rad", {11322.0, 13838.0}},
      {"stiffness_k2_Nm_rad", {11322.0, 13838.0}},
      {"stiffness_k3_Nm_rad", {11322.0, 13838.0}},
      {"lost_motion_rad", {0.0, 5e-4}},
      {"hysteresis_rad", {0.0, 1e-4}},
      {"frf_coherence", {0.9, 1.0}},
      {"omega_a_rad_s", {271.0, 299.4}},
      {"omega_r_rad_s", {323.6, 357.7}},
      {"jm_kgm2", {1.368e-4, 1.512e-4}},
      {"jl_kgm2", {0.1425, 0.1575}},
      {"ks_Nm_rad", {11322.0, 13838.0}},
      {"ds_Nms_rad", {0.5, 4.0}},
      {"gbf_low_db", {-1.0, 1.0}},
      {"gbf_peak_db", {-100.0, 6.0}},
      {"step_rise_time_s", {0.006, 0.02}},
      {"step_overshoot_pct", {-100.0, 5.0}},
      {"step_settling_time_s", {0.0, 0.05}},
      {"step_error_pct", {-1.0, 1.0}},
      {"contact_bounces", {0.0, 0.0}},
      {"peak_contact_torque_Nm", {0.0, 6.0}},
      {"ke_gain_margin_db", {10.0, 1000.0}},
      {"ke_phase_margin_deg", {10.0, 180.0}},
      {"ke_max_abs_z", {0.0, 1.0}},
  };
  return l;
}

struct BatteryRun {
  std::map<std::string, Measurement> m;
  boost::json::object identified;
  std::vector<std::string> errors;
};

BatteryRun run_all(const RigProfile& profile) {
  OfflineExecutor executor(profile);
  BatteryRun out;
  const boost::json::object settings;
  for (const AcceptanceTest* t : all_tests()) {
    TestContext ctx{profile, executor, {}, settings, out.identified, "ttc_mnc"};
    try {
      TestOutput o = t->run(ctx);
      EXPECT_EQ(o.measurements.size(), t->measurements().size()) << t->name();
      EXPECT_FALSE(o.plots.empty()) << t->name();
      for (auto& m : o.measurements) out.m.emplace(m.name, m);
      for (auto& [k, v] : o.identified) out.identified[k] = v;
    } catch (const TestError& e) {
      out.errors.push_back(std::string(t->name()) + ": " + e.what());
    }
  }
  return out;
}

// The measurements outside their limits (or not measured).
std::set<std::string> failing(const BatteryRun& r) {
  std::set<std::string> f;
  for (const auto& [name, limit] : limits()) {
    const auto it = r.m.find(name);
    if (it == r.m.end() || !it->second.value || *it->second.value < limit.low ||
        *it->second.value > limit.high) {
      f.insert(name);
    }
  }
  return f;
}

std::string describe(const BatteryRun& r) {
  std::string s;
  for (const auto& [k, m] : r.m) {
    char line[200];
    std::snprintf(line, sizeof line, "  %-22s %12.6g %s\n", k.c_str(), m.value ? *m.value : NAN,
                  m.unit.c_str());
    s += line;
  }
  for (const auto& e : r.errors) s += "  ERROR " + e + "\n";
  return s;
}

RigProfile profile_with(void (*seed)(SimConfig::Defects&)) {
  RigProfile p = load_profile("default");
  seed(p.sim.defects);
  return p;
}

TEST(AcceptanceMeasurements, EveryTestPromisesWhatItMeasuresWithUnits) {
  std::set<std::string> names;
  for (const AcceptanceTest* t : all_tests()) {
    for (const auto& m : t->measurements()) {
      EXPECT_TRUE(names.insert(m.name).second) << "duplicate " << m.name;
      EXPECT_TRUE(limits().contains(m.name)) << m.name << " has no proposed limit";
      // The battery evaluates a measurement in the unit its name spells (metric_unit()).
      EXPECT_EQ(metric_unit(m.name), m.unit) << m.name;
    }
  }
  EXPECT_EQ(names.size(), limits().size());
  ASSERT_NE(find_test("self_check"), nullptr);
  EXPECT_TRUE(find_test("self_check")->is_gate());
  EXPECT_EQ(find_test("warp"), nullptr);
}

TEST(AcceptanceMeasurements, TheNominalJointPassesAndItsModelIsThePlants) {
  const RigProfile profile = load_profile("default");
  const BatteryRun r = run_all(profile);
  std::printf("%s", describe(r).c_str());
  EXPECT_TRUE(r.errors.empty());
  EXPECT_TRUE(failing(r).empty()) << describe(r);
  const auto& plant = profile.sim;
  auto id = [&](const char* k) { return r.identified.at(k).to_number<double>(); };
  EXPECT_NEAR(id("Jm_kgm2"), plant.plant.Jm_kgm2, 0.03 * plant.plant.Jm_kgm2);
  EXPECT_NEAR(id("Jl_kgm2"), plant.plant.Jl_kgm2, 0.03 * plant.plant.Jl_kgm2);
  EXPECT_NEAR(id("Ks_Nm_rad"), plant.plant.Ks_Nm_rad, 0.03 * plant.plant.Ks_Nm_rad);
  EXPECT_NEAR(id("coulomb_Nm"), plant.coulomb_Nm, 0.10 * plant.coulomb_Nm);
  EXPECT_NEAR(id("Dm_Nms_rad"), plant.plant.Dm_Nms_rad, 0.10 * plant.plant.Dm_Nms_rad);
  EXPECT_NEAR(id("Kt_Nm_A"), plant.plant.Kt_Nm_A, 0.01 * plant.plant.Kt_Nm_A);
  // D_s, the damping of a 2 % damped zero, is biased low by the motor's friction (README.md).
  EXPECT_NEAR(id("Ds_Nms_rad"), plant.Ds_Nms_rad, 0.4 * plant.Ds_Nms_rad);
  EXPECT_NEAR(id("torque_offset_Nm"), 0.0, 0.005);
}

// Issue 14: "The same plan run on the identified twin and on the original gives step metrics
// within 2 %". rigs/plans/step.json on the default profile and on the identified model the
// battery writes (identified_profile_toml()), both with the sensor noise off: with it, the
// overshoot (0.23 %, 9 mN m of a 4 N m step) is the 10 mN m RMS noise's, and a 0.1 % change of
// the Coulomb friction alone moves it by 7 % (README.md). Rise, settling, the peak torque and the
// final value are compared within 2 % (and at least the one sample the times are quantised to);
// the overshoot, 0.08 % of the step without noise, within 0.05 % of the step, absolute.
TEST(AcceptanceMeasurements, TheIdentifiedTwinGivesTheOriginalsStepMetrics) {
  const RigProfile original = load_profile("default");
  const BatteryRun r = run_all(original);
  ASSERT_TRUE(r.errors.empty()) << describe(r);
  const RigProfile twin = parse_profile(
      identified_profile_toml(profile_text("default"), original, r.identified, "twin", "test"),
      "twin");
  std::ifstream in(std::string(JOINTRIG_SOURCE_DIR_PATH) + "/rigs/plans/step.json");
  std::stringstream text;
  text << in.rdbuf();
  boost::json::object plan = boost::json::parse(text.str()).as_object();
  plan["rig"].as_object()["sensors"] = {
      {"torque_noise_Nm", 0.0}, {"accelerometer_noise_rad_s2", 0.0}, {"current_noise_A", 0.0}};
  auto step = [&](const RigProfile& p) {
    const auto parsed = for_profile(parse_plan(boost::json::serialize(plan)), p);
    check_plan(*parsed, p);
    const ExperimentResult e = run_experiment(*parsed, p);
    EXPECT_FALSE(e.failed);
    return e.metrics;
  };
  const auto a = step(original);
  const auto b = step(twin);
  const double sample = original.period_s;
  for (const char* k :
       {"rise_time_s", "settling_time_s", "peak_torsion_torque_Nm", "final_value"}) {
    const double x = a.at(k).to_number<double>();
    const double y = b.at(k).to_number<double>();
    const double tol =
        std::max(0.02 * std::abs(x), std::string_view(k).ends_with("_s") ? sample : 0.0);
    std::printf("  %-24s original %.6g twin %.6g (%+.2f %%)\n", k, x, y, 100.0 * (y - x) / x);
    EXPECT_NEAR(y, x, tol) << k;
  }
  const double oa = a.at("overshoot_pct").to_number<double>();
  const double ob = b.at("overshoot_pct").to_number<double>();
  std::printf("  overshoot_pct            original %.4g twin %.4g\n", oa, ob);
  EXPECT_NEAR(ob, oa, 0.05);
}

struct Seeded {
  const char* name;
  void (*seed)(SimConfig::Defects&);
  std::set<std::string> fails;  // exactly these measurements leave their limits
};

class AcceptanceDefect : public ::testing::TestWithParam<Seeded> {};

TEST_P(AcceptanceDefect, FailsOnTheRightMeasurementsAndNoOther) {
  const BatteryRun r = run_all(profile_with(GetParam().seed));
  std::printf("%s", describe(r).c_str());
  EXPECT_TRUE(r.errors.empty()) << describe(r);
  EXPECT_EQ(failing(r), GetParam().fails) << describe(r);
}

INSTANTIATE_TEST_SUITE_P(
    Defects, AcceptanceDefect,
    ::testing::Values(Seeded{"friction_plus_50pct",
                             [](SimConfig::Defects& d) { d.friction_scale = 1.5; },
                             {"coulomb_Nm", "viscous_Nms_rad", "running_torque_Nm",
                              "starting_torque_Nm", "backdriving_torque_Nm"}},
                      Seeded{"stiffness_minus_20pct",
                             [](SimConfig::Defects& d) { d.stiffness_scale = 0.8; },
                             {"stiffness_k1_Nm_rad", "stiffness_k2_Nm_rad", "stiffness_k3_Nm_rad",
                              "ks_Nm_rad", "omega_a_rad_s", "omega_r_rad_s"}},
                      // The FRF, the drivability and the step preload the gear, so that only
                      // the torque-twist sees the gap (README.md, "Cross-effects").
                      Seeded{"backlash_0_2deg",
                             [](SimConfig::Defects& d) {
                               d.backlash_rad = 0.2 * std::numbers::pi / 180.0;
                             },
                             {"lost_motion_rad"}},
                      Seeded{"torque_offset_0_5Nm",
                             [](SimConfig::Defects& d) { d.torque_offset_Nm = 0.5; },
                             {"torque_zero_Nm"}},
                      Seeded{"kt_minus_10pct",
                             [](SimConfig::Defects& d) { d.kt_error = -0.1; },
                             {"kt_Nm_A", "kt_deviation_pct"}}),
    [](const ::testing::TestParamInfo<Seeded>& i) { return std::string(i.param.name); });

// A trip during a test surfaces as TestError carrying the trip: a torque twist beyond the
// profile's torsion torque limit (30 N m) is asked for through the test's settings.
TEST(AcceptanceMeasurements, ATripIsATestErrorWithTheTrip) {
  const RigProfile profile = load_profile("default");
  OfflineExecutor executor(profile);
  const boost::json::object settings{{"rated_torque_Nm", 19.0}, {"ramp_s", 0.005}};
  const boost::json::object identified;
  TestContext ctx{profile, executor, {}, settings, identified, "ttc_mnc"};
  try {
    (void)find_test("torque_twist")->run(ctx);
    FAIL() << "no trip";
  } catch (const TestError& e) {
    ASSERT_TRUE(e.trip().has_value()) << e.what();
    EXPECT_NE(std::string(e.what()).find("tripped"), std::string::npos) << e.what();
  }
}

TEST(AcceptanceMeasurements, AStoppedBatteryStopsTheTest) {
  const RigProfile profile = load_profile("default");
  OfflineExecutor executor(profile);
  std::stop_source stop;
  stop.request_stop();
  const boost::json::object settings;
  const boost::json::object identified;
  TestContext ctx{profile, executor, stop.get_token(), settings, identified, "ttc_mnc"};
  EXPECT_THROW((void)find_test("kt")->run(ctx), TestError);
}

TEST(AcceptanceMeasurements, ABadSettingNamesIt) {
  const RigProfile profile = load_profile("default");
  OfflineExecutor executor(profile);
  const boost::json::object settings{{"max_torque_Nm", "a lot"}};
  const boost::json::object identified;
  TestContext ctx{profile, executor, {}, settings, identified, "ttc_mnc"};
  try {
    (void)find_test("kt")->run(ctx);
    FAIL() << "accepted";
  } catch (const TestError& e) {
    EXPECT_EQ(std::string(e.what()), "setting max_torque_Nm: must be a finite number");
  }
  // A setting that drives the rig beyond the profile's limits is refused by check_plan().
  const boost::json::object big{{"max_torque_Nm", 25.0}};
  TestContext ctx2{profile, executor, {}, big, identified, "ttc_mnc"};
  try {
    (void)find_test("kt")->run(ctx2);
    FAIL() << "accepted";
  } catch (const TestError& e) {
    EXPECT_NE(std::string(e.what()).find("disturbance"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace jointrig::acceptance
