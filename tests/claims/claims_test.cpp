// The dissertation's claims, checked end to end: a plan, the simulated rig, the controllers that
// the tick runs, and the experiment metrics. These are the slow tests (ctest -L slow).

#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>

#include "daemon/engine/experiment_run.hpp"
#include "daemon/plan/plan.hpp"
#include "rt_core/linear/closed_loop.hpp"
#include "rt_core/linear/plant_model.hpp"
#include "tests/support/closed_loop_sim.hpp"
#include "tests/support/files.hpp"

namespace jointrig {
namespace {

namespace json = boost::json;
namespace fs = std::filesystem;

fs::path source(const std::string& rel) {
  const char* dir = std::getenv("JOINTRIG_SOURCE_DIR");
  return fs::path(dir != nullptr ? dir : ".") / rel;
}

json::value example(const std::string& name) {
  return json::parse(test::read_file(source("rigs/plans/" + name + ".json")));
}

struct Outcome {
  std::shared_ptr<const ExperimentPlan> plan;
  ExperimentResult result;
  const json::object& metrics() const { return result.metrics; }
  double metric(const char* key) const { return result.metrics.at(key).to_number<double>(); }
};

Outcome run(const json::value& plan_json, const std::string& profile = "default") {
  const RigProfile p = load_profile(profile);
  auto plan = plan_from_json(plan_json);
  check_plan(*plan, p);
  return {plan, run_experiment(*plan, p)};
}

// ---------------------------------------------------------------------------------------------
// Every example plan runs, completes and yields its metrics.

// Every example plan runs to completion and passes, but ke_sweep_rrc, which reproduces Fig. 2.20
// on the ideal rig and so fails by design: its 5.0 K_en point is stable, its 5.5 K_en point trips
// on the instability (and the experiment's verdict says so).
TEST(ExamplePlans, EachRunsToCompletion) {
  int n = 0;
  for (const auto& entry : fs::directory_iterator(source("rigs/plans"))) {
    if (entry.path().extension() != ".json") continue;
    ++n;
    SCOPED_TRACE(entry.path().string());
    const Outcome r = run(json::parse(test::read_file(entry.path())));
    EXPECT_FALSE(r.metrics().contains("metrics_error"));
    if (entry.path().stem() == "ke_sweep_rrc") {
      EXPECT_TRUE(r.result.failed);
      const json::array& points = r.metrics().at("points").as_array();
      ASSERT_EQ(points.size(), 2u);
      EXPECT_TRUE(points[0].at("stable").as_bool()) << json::serialize(points[0]);
      EXPECT_EQ(points[1].at("trip").at("reason").as_string(), "instability");
      continue;
    }
    EXPECT_FALSE(r.result.failed) << json::serialize(r.metrics());
    for (const auto& rr : r.result.runs) {
      EXPECT_EQ(
          rr.recording.rows(),
          static_cast<std::size_t>(std::llround(r.plan->duration_s / rr.recording.period_s())));
    }
  }
  EXPECT_GE(n, 5);
}

// ---------------------------------------------------------------------------------------------
// (a) Sections 2.3.4 and 3.2.4, Fig. 3.9: back-driven by the disturbance actuator, the LTC with
// DOB vibrates near omega_a (2.28); the TTC with MNC suppresses the vibration (3.27). Both keep
// the ideal low-frequency back-forward drivability 1/J_ln (2.8). On the default (realistic) rig.

TEST(Claims, LtcVibratesNearOmegaAWhileTtcSuppressesIt) {
  json::value plan = example("backdrive");
  plan.as_object()["controller"] = {{"type", "ltc_dob"}};
  const Outcome ltc = run(plan);
  plan.as_object()["controller"] = {{"type", "ttc_mnc"}};
  const Outcome ttc = run(plan);
  const double omega_a = load_profile("default").plant.omega_a();
  EXPECT_NEAR(ltc.metric("residual_frequency_rad_s"), omega_a, 0.03 * omega_a);
  EXPECT_LT(10.0 * ttc.metric("residual_vibration_rms_rad_s2"),
            ltc.metric("residual_vibration_rms_rad_s2"));
  EXPECT_LT(std::abs(ltc.metric("gbf_low_db")), 1.0);
  EXPECT_LT(std::abs(ttc.metric("gbf_low_db")), 1.0);
  // The TTC also lowers the impact torque of the push (Section 3.3.2).
  EXPECT_LT(ttc.metric("impact_torque_Nm"), ltc.metric("impact_torque_Nm"));
  std::cout << "ltc_dob: residual " << ltc.metric("residual_vibration_rms_rad_s2") << " rad/s^2 at "
            << ltc.metric("residual_frequency_rad_s") << " rad/s, G_bf " << ltc.metric("gbf_low_db")
            << " dB; ttc_mnc: residual " << ttc.metric("residual_vibration_rms_rad_s2")
            << " rad/s^2, G_bf " << ttc.metric("gbf_low_db") << " dB\n";
}

// ---------------------------------------------------------------------------------------------
// (b) Table 2.1 and Section 2.4.8: the conventional LTC on RRC is stable at K_e = 5.0 K_en and
// unstable at 5.5 K_en; Section 4.5: the LTC on ERRC is stable at both, and over 0.014 ... 394.8
// K_en with the K_e / K_en pairs of Section 4.5.1.

json::value ke_sweep(const std::string& controller, const json::value& rig,
                     const std::vector<std::pair<double, double>>& points) {
  json::value plan = example("ke_sweep");
  auto& o = plan.as_object();
  o["controller"] = {{"type", controller}};
  o["rig"] = rig;
  json::array pts;
  for (const auto& [ke, ken] : points) pts.push_back({{"Ke_Nm_rad", ke}, {"Ken_Nm_rad", ken}});
  o["points"] = std::move(pts);
  return plan;
}

// The ideal linear rig with the analysis' plant: viscous motor friction only (D_s = D_e = 0).
const json::value kIdealAnalysisRig = json::parse(
    R"({"ideal": true, "plant": {"Ds_Nms_rad": 0}, "environment": {"mode": "bilateral", "De_Nms_rad": 0}})");

// The discrete linear model of the same loop, for the verdicts of the simulation.
bool linear_loop_stable(const std::string& controller, double ke, double ken) {
  const RigProfile p = load_profile("default");
  PlantParams nominal = p.plant;
  nominal.Ke_Nm_rad = ken;
  const Controller c = make_controller({controller, {}, {}}, nominal, p.period_s);
  PlantModelOptions o;
  o.Ke_Nm_rad = ke;
  return close_loop(c.diagram(), two_inertia_model(p.plant, o), {"plant.tau_s_Nm"})
      .linear_model(p.period_s)
      .is_stable();
}

TEST(Claims, RrcLtcIsStableAtFiveAndUnstableAtFiveAndAHalfKen) {
  const double ken = 2592.0;
  const Outcome r =
      run(ke_sweep("rrc_ltc", kIdealAnalysisRig, {{5.0 * ken, ken}, {5.5 * ken, ken}}));
  const auto& pts = r.metrics().at("points").as_array();
  EXPECT_TRUE(pts[0].at("stable").as_bool()) << json::serialize(pts[0]);
  EXPECT_FALSE(pts[1].at("stable").as_bool()) << json::serialize(pts[1]);
  EXPECT_LT(pts[0].at("growth_rate_1_s").to_number<double>(), 0.0);
  EXPECT_GT(pts[1].at("growth_rate_1_s").to_number<double>(), 0.0);
  EXPECT_TRUE(linear_loop_stable("rrc_ltc", 5.0 * ken, ken));
  EXPECT_FALSE(linear_loop_stable("rrc_ltc", 5.5 * ken, ken));
}

TEST(Claims, RrcLtcBoundaryOnTheDefaultRig) {
  // With the realistic rig's torsion and environment damping (D_s = 2, D_e = 1 N m s/rad) and
  // its sensors, the boundary moves beyond 5.5 K_en; it is printed for the record.
  const double ken = 2592.0;
  std::vector<std::pair<double, double>> points;
  for (double ratio = 5.0; ratio <= 7.01; ratio += 0.25) points.emplace_back(ratio * ken, ken);
  const Outcome r = run(ke_sweep("rrc_ltc", example("ke_sweep").at("rig"), points));
  const auto& pts = r.metrics().at("points").as_array();
  // The first point that is not stable trips (the supervisor's instability trip); the trip is
  // latched, so the points after it do not run.
  double last_stable = 0.0;
  std::size_t first_unstable = pts.size();
  for (std::size_t i = 0; i < pts.size(); ++i) {
    const auto& stable = pts[i].at("stable");
    if (stable.is_bool() && stable.as_bool() && first_unstable == pts.size()) {
      last_stable = pts[i].at("ratio").to_number<double>();
    } else if (first_unstable == pts.size()) {
      first_unstable = i;
    }
  }
  EXPECT_TRUE(pts.front().at("stable").as_bool());
  ASSERT_LT(first_unstable, pts.size());
  EXPECT_EQ(pts[first_unstable].at("trip").at("reason").as_string(), "instability");
  for (std::size_t i = first_unstable + 1; i < pts.size(); ++i) {
    EXPECT_TRUE(pts[i].at("stable").is_null()) << json::serialize(pts[i]);
    EXPECT_EQ(pts[i].at("end").as_string(), "not run: the rig tripped at an earlier point");
  }
  std::cout << "rrc_ltc on the default rig: stable up to K_e = " << last_stable
            << " K_en, unstable from " << last_stable + 0.25 << " K_en\n";
}

TEST(Claims, ErrcLtcIsStableAtFiveAndFiveAndAHalfKen) {
  const Outcome r =
      run(ke_sweep("errc_ltc", kIdealAnalysisRig, {{7896.0, 1579.0}, {7896.0, 1435.0}}));
  for (const auto& p : r.metrics().at("points").as_array()) {
    EXPECT_TRUE(p.at("stable").as_bool()) << json::serialize(p);
    EXPECT_LT(p.at("growth_rate_1_s").to_number<double>(), 0.0) << json::serialize(p);
  }
  EXPECT_TRUE(linear_loop_stable("errc_ltc", 7896.0, 1435.0));
}

TEST(Claims, ErrcLtcIsStableOverTheKeRangeOfSection451OnTheDefaultRig) {
  const Outcome r = run(example("ke_sweep"));
  const auto& pts = r.metrics().at("points").as_array();
  ASSERT_EQ(pts.size(), 5u);  // 5.0, 5.5, 0.014, 39.48, 394.8
  for (const auto& p : pts) {
    EXPECT_TRUE(p.at("stable").as_bool()) << json::serialize(p);
    EXPECT_EQ(p.at("end").as_string(), "completed");
    // Stable and tracking: within 5 % of the 4 N m command at the end.
    EXPECT_LT(std::abs(p.at("steady_state_error").to_number<double>()), 0.2) << json::serialize(p);
  }
  EXPECT_TRUE(r.metrics().at("all_stable").as_bool());
}

// ---------------------------------------------------------------------------------------------
// (c) Section 5.3.2, Figs. 5.7 and 5.9: force impulse control from free motion: a push, one
// contact without bouncing, and the load comes to rest at the environment.

TEST(Claims, ForceImpulseMakesOneContactWithoutBouncingAndComesToRest) {
  const Outcome r = run(example("contact"));
  EXPECT_EQ(r.metrics().at("contacts").as_int64(), 1);
  EXPECT_EQ(r.metrics().at("bounces").as_int64(), 0);
  EXPECT_TRUE(r.metrics().at("at_rest").as_bool());
  EXPECT_LT(std::abs(r.metric("final_velocity_rad_s")), 0.01);
  EXPECT_GT(r.metric("approach_velocity_rad_s"), 0.05);  // it did move towards the block
  std::cout << "force_impulse: approach " << r.metric("approach_velocity_rad_s")
            << " rad/s, rest after " << r.metric("time_to_rest_s") << " s, impact torque "
            << r.metric("impact_torque_Nm") << " N m, restitution " << r.metric("restitution")
            << ", final distance " << r.metric("final_distance_rad") << " rad\n";
}

// ---------------------------------------------------------------------------------------------
// (d) The open-loop FRF of the motor current identifies the profile's joint (Table 3.1 values,
// as reconstructed in rt_core/PARAMETERS.md) on the realistic rig.

TEST(Claims, FrfIdentifiesTheJoint) {
  const Outcome r = run(example("frf"));
  ASSERT_TRUE(r.metrics().at("identified").as_bool()) << json::serialize(r.metrics());
  const auto& id = r.metrics().at("identification").as_object();
  const PlantParams p = load_profile("default").plant;
  auto get = [&](const char* k) { return id.at(k).to_number<double>(); };
  EXPECT_NEAR(get("omega_a_rad_s"), p.omega_a(), 0.02 * p.omega_a());
  EXPECT_NEAR(get("omega_r_rad_s"), p.omega_r(), 0.02 * p.omega_r());
  EXPECT_NEAR(get("Jl_kgm2"), p.Jl_kgm2, 0.05 * p.Jl_kgm2);
  EXPECT_NEAR(get("Ks_Nm_rad"), p.Ks_Nm_rad, 0.05 * p.Ks_Nm_rad);
  EXPECT_NEAR(get("Jm_kgm2"), p.Jm_kgm2, 0.05 * p.Jm_kgm2);
  std::cout << "identified: " << json::serialize(id) << "\n";
}

// ---------------------------------------------------------------------------------------------
// Simulation against analysis: in the ideal linear configuration the simulated closed loop is
// the discrete linear model close_loop(controller, plant).linear_model(Ts) of the same diagram.

void expect_matches_linear_model(const std::string& controller, const json::value& rig,
                                 double amplitude, double duration_s) {
  SCOPED_TRACE(controller);
  json::value plan = example("step");
  auto& o = plan.as_object();
  o["controller"] = {{"type", controller}};
  o["rig"] = rig;
  o["duration_s"] = duration_s;
  o["reference"] = {{"type", "step"}, {"amplitude", amplitude}, {"start_s", 0.02}};
  o["metrics"] = json::object{};
  const Outcome r = run(plan);
  ASSERT_FALSE(r.result.failed);
  const Recording& rec = r.result.runs.front().recording;

  const RigProfile profile = load_profile("default");
  const SimConfig sim = sim_config_for(*r.plan, profile).effective();
  PlantParams truth = sim.plant;
  truth.Jl_kgm2 = sim.load_inertia_kgm2();
  PlantModelOptions po;
  po.Ds_Nms_rad = sim.Ds_Nms_rad;
  if (sim.environment.mode == EnvironmentMode::bilateral) {
    po.Ke_Nm_rad = sim.environment.Ke_Nm_rad;
    po.De_Nms_rad = sim.environment.De_Nms_rad;
  }
  const Controller c = make_controller({controller, {}, {}}, profile.plant, profile.period_s);
  const StateSpace loop =
      close_loop(c.diagram(), two_inertia_model(truth, po),
                 {"plant.tau_s_Nm", "plant.a_l_rad_s2", "plant.theta_m_rad", "iq_ref_A"})
          .linear_model(profile.period_s);
  Eigen::VectorXd x = Eigen::VectorXd::Zero(loop.states());
  std::vector<std::vector<double>> lin(4);
  for (std::size_t k = 0; k < rec.rows(); ++k) {
    const Eigen::Vector2d u(r.plan->reference(static_cast<double>(k) * profile.period_s), 0.0);
    const Eigen::VectorXd y = loop.C * x + loop.D * u;
    for (int i = 0; i < 4; ++i) lin[static_cast<std::size_t>(i)].push_back(y(i));
    x = loop.A * x + loop.B * u;
  }
  const char* names[] = {"tau_s_Nm", "a_l_rad_s2", "theta_m_rad", "iq_ref_A"};
  for (int i = 0; i < 4; ++i) {
    const auto sim_ch = rec.channel(names[i]);
    const std::vector<double> s(sim_ch.begin(), sim_ch.end());
    const double e = test::nrmse(s, lin[static_cast<std::size_t>(i)]);
    EXPECT_LT(e, 0.01) << names[i];
    std::cout << controller << " " << names[i] << " NRMSE " << e << "\n";
  }
}

TEST(SimulationAgainstAnalysis, IdealRigMatchesTheDiscreteLinearModel) {
  const json::value free = json::parse(R"({"ideal": true, "environment": {"mode": "none"}})");
  const json::value wall =
      json::parse(R"({"ideal": true, "environment": {"mode": "bilateral", "theta_c_rad": 0}})");
  expect_matches_linear_model("ttc_mnc", free, 4.0, 0.3);        // tau_s^ref [N m]
  expect_matches_linear_model("errc_ltc", wall, 4.0, 1.0);       // tau_l^cmd [N m]
  expect_matches_linear_model("force_impulse", wall, 0.2, 1.0);  // P^cmd [N m s]
}

}  // namespace
}  // namespace jointrig
