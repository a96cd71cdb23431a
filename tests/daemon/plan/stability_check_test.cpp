// The pre-run stability check (daemon/plan/stability_check.hpp) and the 1 kHz profile's design
// options: unit tests on the check, the profile's margins for every controller it allows, and
// the REST and command-line paths against a real jointrigd and jointrig (refused with the margins
// in the message; passes with the profile's options and runs; an admin's override is recorded;
// an operator's is refused).

#include "daemon/plan/stability_check.hpp"

#include <gtest/gtest.h>

#include <boost/json.hpp>
#include <chrono>
#include <filesystem>
#include <fstream>
#include <numbers>
#include <thread>

#include "daemon/access/token_store.hpp"
#include "daemon/plan/plan.hpp"
#include "db/store.hpp"
#include "rt_core/analysis/frequency_response.hpp"
#include "rt_core/analysis/joint_loop.hpp"
#include "rt_core/analysis/loop_cut.hpp"
#include "rt_core/analysis/margins.hpp"
#include "rt_core/analysis/stability.hpp"
#include "tests/daemon/cli/run_cli.hpp"
#include "tests/support/daemon_fixture.hpp"
#include "tests/support/files.hpp"
#include "tests/support/http_client.hpp"
#include "tests/support/temp_dir.hpp"

namespace jointrig {
namespace {

namespace json = boost::json;
namespace fs = std::filesystem;

using test::source_dir;

// errc_ltc with the seed's velocity loop (omega_n = 1000 rad/s, zeta = 1): unstable at 1 kHz with
// one period of delay (max |z| = 2.0). The same controller without options takes the 1 kHz
// profile's [design.errc_ltc] and is stable. The rig's sensors are those of the analysed plant
// (exact encoders and velocity): the realistic [sim] drive's velocity estimate, a backward
// difference of the encoder angle, lags by half a period, which at 1 kHz the analysis does not
// model and which makes the tuned loop trip on torsion_torque_limit (README: open).
const char* const kSeedErrc = R"({"type":"step","controller":{"type":"errc_ltc",
  "options":{"omega_n_rad_s":1000,"zeta":1}},
  "rig":{"environment":{"mode":"bilateral","Ke_Nm_rad":2592,"theta_c_rad":0},
         "sensors":{"encoder_counts":0,"load_encoder_counts":0,"velocity_filter_rad_s":0}},
  "duration_s":0.5,"reference":{"type":"step","amplitude":1.0,"start_s":0.05}})";
const char* const kProfileErrc = R"({"type":"step","controller":{"type":"errc_ltc"},
  "rig":{"environment":{"mode":"bilateral","Ke_Nm_rad":2592,"theta_c_rad":0},
         "sensors":{"encoder_counts":0,"load_encoder_counts":0,"velocity_filter_rad_s":0}},
  "duration_s":0.5,"reference":{"type":"step","amplitude":1.0,"start_s":0.05}})";

void write_file(const std::string& path, const std::string& text) {
  std::ofstream(path) << text;
}

StabilityReport check(const std::string& plan_json, const RigProfile& profile) {
  const auto plan = for_profile(parse_plan(plan_json), profile);
  check_plan(*plan, profile);
  return check_stability(*plan, profile);
}

TEST(StabilityCheck, EveryExamplePlanPassesOnTheDefaultProfile) {
  const RigProfile profile = load_profile("default");
  int plans = 0;
  for (const auto& entry : fs::directory_iterator(source_dir() / "rigs" / "plans")) {
    if (entry.path().extension() != ".json") continue;  // rigs/plans/1khz: the CAN profiles'
    const StabilityReport r = check(test::read_file(entry.path()), profile);
    EXPECT_FALSE(r.refuses()) << entry.path() << ": " << r.summary;
    ++plans;
  }
  EXPECT_GE(plans, 6);
}

TEST(StabilityCheck, RefusesTheSeedGainsOnTheOneKilohertzProfileWithMarginsInTheSummary) {
  const RigProfile profile = load_profile("sim_1khz");
  const StabilityReport seed = check(kSeedErrc, profile);
  EXPECT_TRUE(seed.refuses());
  EXPECT_GT(seed.max_abs_z, 1.9);
  for (const char* part : {"unstable", "largest |z| = 2", "GM", "PM", "command delay 1 period",
                           "Ts = 0.001 s", "ctrl.loop_feedback"}) {
    EXPECT_NE(seed.summary.find(part), std::string::npos) << part << " in " << seed.summary;
  }
  const StabilityReport tuned = check(kProfileErrc, profile);
  EXPECT_FALSE(tuned.refuses()) << tuned.summary;
  EXPECT_TRUE(tuned.stable);
  EXPECT_LT(tuned.max_abs_z, 1.0);
  // The same seed plan is stable on the 8 kHz profile without delay.
  EXPECT_FALSE(check(kSeedErrc, load_profile("default")).refuses());
  // The delay is what makes the difference at 1 kHz: without it, the seed's errc_ltc is stable.
  RigProfile no_delay = profile;
  no_delay.delay_periods = 0;
  EXPECT_FALSE(check(kSeedErrc, no_delay).refuses());
}

TEST(StabilityCheck, JudgesTheEnvironmentThePlanDeclares) {
  // ttc_mnc is designed for the free load: stable (marginal) there, unstable against K_en.
  const RigProfile profile = load_profile("default");
  const StabilityReport free = check(R"({"type":"step","controller":{"type":"ttc_mnc"},
    "rig":{"environment":{"mode":"none"}},"duration_s":0.1,
    "reference":{"type":"step","amplitude":1.0}})",
                                     profile);
  EXPECT_FALSE(free.refuses()) << free.summary;
  EXPECT_EQ(free.ke_ratio, 0.0);
  const StabilityReport wall = check(R"({"type":"step","controller":{"type":"ttc_mnc"},
    "rig":{"environment":{"mode":"bilateral"}},"duration_s":0.1,
    "reference":{"type":"step","amplitude":1.0}})",
                                     profile);
  EXPECT_TRUE(wall.refuses()) << wall.summary;
  EXPECT_EQ(wall.ke_ratio, 1.0);
  // A unilateral wall: in contact (unstable) counts.
  EXPECT_TRUE(check(R"({"type":"step","controller":{"type":"ttc_mnc"},
    "rig":{"environment":{"mode":"unilateral"}},"duration_s":0.1,
    "reference":{"type":"step","amplitude":1.0}})",
                    profile)
                  .refuses());
}

TEST(StabilityCheck, ProfileRefusesControllersItDoesNotAllow) {
  const RigProfile profile = load_profile("sim_1khz");
  try {
    check_plan(
        *for_profile(parse_plan(test::read_file(source_dir() / "rigs" / "plans" / "step.json")),
                     profile),
        profile);
    FAIL() << "ttc_mnc is not allowed on sim_1khz";
  } catch (const PlanError& e) {
    EXPECT_EQ(e.field(), "controller.type");
    EXPECT_NE(std::string(e.what()).find("not allowed on profile sim_1khz"), std::string::npos)
        << e.what();
  }
}

// Issue 13: every controller the 1 kHz profile allows, designed with its options for the nominal
// plant, discrete at 1 ms with one period of delay, has GM >= 6 dB and PM >= 30 deg at the
// nominal K_e, at its cut, with a closed loop that is stable and an open loop without a pole
// outside the unit circle (so that the margins mean what they say).
TEST(StabilityCheck, OneKilohertzProfileMeetsItsMargins) {
  const RigProfile p = load_profile("sim_1khz");
  ASSERT_EQ(p.period_s, 1e-3);
  ASSERT_EQ(p.delay_periods, 1);
  ASSERT_FALSE(p.allowed_controllers.empty());
  const auto grid = analysis::logspace(0.1, std::numbers::pi / p.period_s * (1 - 1e-9), 1000);
  for (const auto& type : p.allowed_controllers) {
    const ControllerSpec spec = profile_design(p, {type, {}, {}});
    analysis::JointLoopOptions o;
    o.ke_ratio = 1.0;
    o.delay_periods = p.delay_periods;
    const Diagram loop = analysis::joint_loop(spec, p.plant, p.period_s, o);
    const auto closed = analysis::pole_report(loop.linear_model(p.period_s));
    if (type == "none") {  // no controller: the plant alone, no loop to have margins
      EXPECT_TRUE(closed.stable || closed.marginal) << closed.worst;
      continue;
    }
    // Marginal only by structure: force_impulse_ltc integrates its reference, velocity_pi's
    // FPIDO leaves the load-environment mode undamped (rt_core/analysis/README.md).
    EXPECT_TRUE(closed.stable || closed.marginal) << type << ": max |z| = " << closed.worst;
    std::string cut = "iq_ref_A";
    for (const auto& n : loop.nodes()) {
      for (const auto& s : n.outputs) {
        if (s == analysis::kLoopFeedback) cut = s;
      }
    }
    const StateSpace l = analysis::open_loop(loop, cut, p.period_s);
    const auto open = analysis::pole_report(l);
    EXPECT_TRUE(open.stable || open.marginal) << type << ": open loop max |z| = " << open.worst;
    const analysis::LoopMargins m = analysis::margins(l, grid);
    ASSERT_TRUE(m.gain_margin.has_value()) << type;
    ASSERT_TRUE(m.phase_margin.has_value()) << type;
    EXPECT_GE(m.gain_margin->margin, 6.0) << type;
    EXPECT_GE(m.phase_margin->margin, 30.0) << type;
    // The seed's options are not enough: the same controller without the profile's is unstable.
    const auto seed = analysis::pole_report(
        analysis::joint_loop({type, {}, {}}, p.plant, p.period_s, o).linear_model(p.period_s));
    EXPECT_FALSE(seed.stable || seed.marginal) << type << " is stable with the seed's options too";
  }
}

TEST(StabilityCheck, ProfileDesignKeysAreChecked) {
  const std::string base = test::read_file(source_dir() / "rigs" / "profiles" / "sim_1khz.toml");
  const auto field_of = [&](const std::string& extra) {
    try {
      (void)parse_profile(base + extra, "t.toml");
    } catch (const ProfileError& e) {
      return e.field();
    }
    return std::string("(accepted)");
  };
  EXPECT_EQ(field_of("\n[design.errc_ltc2]\nzeta = 1.0\n"), "design.errc_ltc2");
  RigProfile ok = parse_profile(base, "t.toml");
  EXPECT_EQ(ok.design.at("errc_ltc").options.at("omega_n_rad_s"), 200.0);
  const auto replace = [&](const std::string& from, const std::string& to) {
    std::string t = base;
    t.replace(t.find(from), from.size(), to);
    try {
      (void)parse_profile(t, "t.toml");
    } catch (const ProfileError& e) {
      return e.field();
    }
    return std::string("(accepted)");
  };
  EXPECT_EQ(
      replace("zeta = 0.7\n\n[design.force_impulse]", "zetta = 0.7\n\n[design.force_impulse]"),
      "design.errc_ltc.zetta");
  EXPECT_EQ(replace("omega_n_rad_s = 200.0", "omega_n_rad_s = -1.0"),
            "design.errc_ltc.omega_n_rad_s");
  EXPECT_EQ(replace("omega_n_rad_s = 200.0", "omega_n_rad_s = \"fast\""),
            "design.errc_ltc.omega_n_rad_s");
  EXPECT_EQ(replace("\"velocity_pi\"]", "\"velocity_pi\", \"pid\"]"), "design.controllers");
  EXPECT_EQ(replace("\"none\", ", ""), "(accepted)");
  EXPECT_EQ(replace("delay_periods = 1", "delay_periods = 17"), "rig.delay_periods");
  EXPECT_EQ(replace("delay_periods = 1", "delay_periods = 1.5"), "rig.delay_periods");
  EXPECT_EQ(replace("delay_periods = 1", "delay_periods = -1"), "rig.delay_periods");
  EXPECT_EQ(replace("[design.velocity_pi]", "[design.ttc_mnc]"), "design.ttc_mnc");
}

// --- REST against a real jointrigd on the 1 kHz profile, with tokens --------------------------

class StabilityApi : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    daemon_ = new test::DaemonWithTokens({"operator", "admin"},
                                         {"--pace", "fast", "--profile", "sim_1khz"});
    operator_ = &daemon_->token("operator");
    admin_ = &daemon_->token("admin");
  }
  static void TearDownTestSuite() { delete daemon_; }
  static test::HttpResult call(const std::string& method, const std::string& target,
                               const std::string& body, const std::string& token) {
    return daemon_->call(method, target, body, token);
  }
  static json::object experiment(std::int64_t id) {
    return json::parse(
               call("GET", "/api/v1/experiments/" + std::to_string(id), "", *operator_).body)
        .as_object();
  }
  static std::string wait_final(std::int64_t id) {
    const auto end = std::chrono::steady_clock::now() + std::chrono::seconds(60);
    while (std::chrono::steady_clock::now() < end) {
      std::string s(experiment(id).at("status").as_string());
      if (s != "queued" && s != "running") return s;
      std::this_thread::sleep_for(std::chrono::milliseconds(50));
    }
    return "timeout";
  }
  static std::string with_override(const std::string& plan) {
    json::object o = json::parse(plan).as_object();
    o["override_stability"] = true;
    return json::serialize(o);
  }

  static const std::string* operator_;
  static const std::string* admin_;
  static test::DaemonWithTokens* daemon_;
};

const std::string* StabilityApi::operator_ = nullptr;
const std::string* StabilityApi::admin_ = nullptr;
test::DaemonWithTokens* StabilityApi::daemon_ = nullptr;

TEST_F(StabilityApi, UnstablePlanIsRefusedWithItsMargins) {
  const auto before = json::parse(call("GET", "/api/v1/experiments", "", *operator_).body);
  const auto r = call("POST", "/api/v1/experiments", kSeedErrc, *operator_);
  ASSERT_EQ(r.status, 409u) << r.body;
  const auto e = json::parse(r.body).at("error");
  EXPECT_EQ(e.at("code").as_string(), "unstable");
  EXPECT_EQ(e.at("field").as_string(), "controller");
  const std::string m(e.at("message").as_string());
  for (const char* part :
       {"largest |z| = 2", "GM = ", "PM = ", "command delay 1 period", "override_stability"}) {
    EXPECT_NE(m.find(part), std::string::npos) << part << " in " << m;
  }
  // Nothing was queued.
  const auto after = json::parse(call("GET", "/api/v1/experiments", "", *operator_).body);
  EXPECT_EQ(after.at("total"), before.at("total"));
}

TEST_F(StabilityApi, SameControllerWithTheProfilesOptionsPassesAndRuns) {
  const auto r = call("POST", "/api/v1/experiments", kProfileErrc, *operator_);
  ASSERT_EQ(r.status, 201u) << r.body;
  const std::int64_t id = json::parse(r.body).at("id").as_int64();
  EXPECT_EQ(wait_final(id), "completed") << daemon_->process().log();
  const json::object e = experiment(id);
  // The run was designed with the profile's options (its gains as stored).
  EXPECT_EQ(e.at("run").at("period_s").as_double(), 1e-3);
  EXPECT_EQ(e.at("run").at("profile").as_string(), "sim_1khz");
}

TEST_F(StabilityApi, OperatorCannotOverride) {
  const auto r = call("POST", "/api/v1/experiments", with_override(kSeedErrc), *operator_);
  ASSERT_EQ(r.status, 403u) << r.body;
  const auto e = json::parse(r.body).at("error");
  EXPECT_EQ(e.at("field").as_string(), "override_stability");
  EXPECT_NE(std::string(e.at("message").as_string()).find("admin"), std::string::npos);
}

TEST_F(StabilityApi, AdminOverrideRunsAndIsRecordedWithTheRun) {
  const auto r = call("POST", "/api/v1/experiments", with_override(kSeedErrc), *admin_);
  ASSERT_EQ(r.status, 201u) << r.body;
  const std::int64_t id = json::parse(r.body).at("id").as_int64();
  // The loop is unstable on the rig too: the supervisor ends it.
  EXPECT_EQ(wait_final(id), "tripped") << daemon_->process().log();
  const json::object e = experiment(id);
  EXPECT_EQ(e.at("plan").at("override_stability").as_bool(), true);
  EXPECT_EQ(e.at("submitted_by").as_string(), "admin-user");
  EXPECT_NE(daemon_->process().log().find("stability check overridden by admin-user"),
            std::string::npos);
  // An operator may not rerun the overridden plan; an admin may.
  EXPECT_EQ(
      call("POST", "/api/v1/experiments/" + std::to_string(id) + "/rerun", "", *operator_).status,
      403u);
}

// --- jointrig run ------------------------------------------------------------------------------

TEST(StabilityCli, RunRefusesAnUnstablePlanUnlessOverridden) {
  const test::TempDir dir;
  const std::string seed = dir.file("seed.json");
  const std::string tuned = dir.file("tuned.json");
  write_file(seed, kSeedErrc);
  write_file(tuned, kProfileErrc);
  const auto refused = test::run_cli("run " + seed + " --profile sim_1khz --json");
  EXPECT_EQ(refused.status, 2) << refused.out;
  const auto err = json::parse(refused.out).at("error");
  EXPECT_EQ(err.at("field").as_string(), "controller");
  EXPECT_NE(std::string(err.at("message").as_string()).find("largest |z|"), std::string::npos);
  const auto ok = test::run_cli("run " + tuned + " --profile sim_1khz --json");
  EXPECT_EQ(ok.status, 0) << ok.out;
  // Overridden, it runs, and the rig trips: the verdict is a failure.
  const auto over =
      test::run_cli("run " + seed + " --profile sim_1khz --override-stability --json");
  EXPECT_EQ(over.status, 1) << over.out;
}

}  // namespace
}  // namespace jointrig
