// POST /api/v1/analysis/{kind} and the analytic curve of GET /api/v1/experiments/{id}/frf over
// real HTTP against a real jointrigd with tokens: the API answers with the document of the
// shared analysis (daemon/plan/analysis_document.hpp), byte for byte, the dissertation's numbers
// come through it, bad requests are 400 naming their field; the measured back-drivability of a
// run agrees with the analytic one of its controller where the estimate is good.

#include <gtest/gtest.h>

#include <boost/json.hpp>
#include <cmath>
#include <complex>
#include <numbers>
#include <thread>

#include "daemon/access/token_store.hpp"
#include "daemon/plan/analysis_document.hpp"
#include "daemon/plan/design_document.hpp"
#include "db/store.hpp"
#include "tests/daemon/cli/run_cli.hpp"
#include "tests/support/daemon_fixture.hpp"
#include "tests/support/files.hpp"
#include "tests/support/http_client.hpp"
#include "tests/support/temp_dir.hpp"
#include "web/json_text.hpp"

namespace jointrig {
namespace {

namespace json = boost::json;
using test::http_request;
using test::HttpResult;

using test::read_file;

// One daemon for the suite (its state is only the experiments the FRF tests add).
class AnalysisApi : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    daemon_ = new test::DaemonWithTokens({"viewer", "operator"}, {"--pace", "fast"});
    viewer_ = &daemon_->token("viewer");
    operator_ = &daemon_->token("operator");
  }
  static void TearDownTestSuite() { delete daemon_; }

  static HttpResult call(const std::string& method, const std::string& target,
                         const std::string& body, const std::string& token) {
    return daemon_->call(method, target, body, token);
  }
  static HttpResult analysis(const std::string& kind, const std::string& body) {
    return call("POST", "/api/v1/analysis/" + kind, body, *viewer_);
  }
  // The 400 of a bad request names `field`.
  static void expect_bad(const std::string& kind, const std::string& body,
                         const std::string& field) {
    const HttpResult r = analysis(kind, body);
    ASSERT_EQ(r.status, 400u) << kind << " " << body << ": " << r.body;
    const auto e = json::parse(r.body).at("error");
    EXPECT_EQ(e.at("code").as_string(), "bad_request");
    EXPECT_EQ(e.at("field").as_string(), field) << kind << " " << body << ": " << r.body;
    EXPECT_NE(std::string(e.at("message").as_string()).find(field), std::string::npos) << r.body;
  }
  // The document of the shared analysis, as the API serialises it.
  static std::string expected(const AnalysisRequest& r, const std::string& profile = "default") {
    return json_text(analyze(r, load_profile(profile)).document);
  }
  // Submits the plan and waits for its end; the experiment's id.
  static std::string completed(const std::string& plan) {
    const HttpResult s = call("POST", "/api/v1/experiments", plan, *operator_);
    EXPECT_EQ(s.status, 201u) << s.body;
    std::string id = std::to_string(json::parse(s.body).at("id").as_int64());
    std::string status;
    for (int i = 0; i < 1200; ++i) {
      status = json::parse(call("GET", "/api/v1/experiments/" + id, {}, *viewer_).body)
                   .at("status")
                   .as_string();
      if (status != "queued" && status != "running") break;
      std::this_thread::sleep_for(std::chrono::milliseconds(50));
    }
    EXPECT_EQ(status, "completed") << daemon_->process().log();
    return id;
  }
  static json::value completed_frf(const std::string& plan) {
    const std::string id = completed(plan);
    const HttpResult f = call("GET", "/api/v1/experiments/" + id + "/frf", {}, *viewer_);
    EXPECT_EQ(f.status, 200u) << f.body;
    return json::parse(f.body);
  }

  static test::DaemonWithTokens* daemon_;
  static const std::string* viewer_;
  static const std::string* operator_;
};

test::DaemonWithTokens* AnalysisApi::daemon_ = nullptr;
const std::string* AnalysisApi::viewer_ = nullptr;
const std::string* AnalysisApi::operator_ = nullptr;

AnalysisRequest request(const std::string& what, const std::string& controller) {
  AnalysisRequest r;
  r.what = what;
  r.controller.type = controller;
  return r;
}

// Table 2.1: the conventional RRC load-side torque control has GM 11.8 dB at K_en and a
// negative GM, an unstable loop, at 5.5 K_en; its stability ends between 5 and 5.5 K_en.
TEST_F(AnalysisApi, MarginsAndKeBoundaryOfRrcLtcAreTable21) {
  HttpResult r = analysis("margins", R"({"controller":"rrc_ltc","ke_ratios":[1,5.5]})");
  ASSERT_EQ(r.status, 200u) << r.body;
  AnalysisRequest want = request("margins", "rrc_ltc");
  want.ke_ratios = {1.0, 5.5};
  EXPECT_EQ(r.body, expected(want));
  const auto v = json::parse(r.body);
  EXPECT_EQ(v.at("cut").as_string(), "ctrl.loop_feedback");
  const auto& res = v.at("results").as_array();
  ASSERT_EQ(res.size(), 2u);
  EXPECT_NEAR(res[0].at("gain_margin_dB").to_number<double>(), 11.789, 0.3);
  EXPECT_TRUE(res[0].at("closed_loop_stable").as_bool());
  EXPECT_NEAR(res[1].at("gain_margin_dB").to_number<double>(), -5.508, 0.3);
  EXPECT_FALSE(res[1].at("closed_loop_stable").as_bool());
  EXPECT_EQ(res[1].at("closed_loop").as_string(), "unstable");

  r = analysis("ke-boundary", R"({"controller":"rrc_ltc"})");
  ASSERT_EQ(r.status, 200u) << r.body;
  EXPECT_EQ(r.body, expected(request("ke-boundary", "rrc_ltc")));
  const double upper = json::parse(r.body).at("upper_ke_ratio").to_number<double>();
  EXPECT_GT(upper, 5.0);
  EXPECT_LT(upper, 5.5);
}

TEST_F(AnalysisApi, BodeHasOneCurvePerRatioOnTheRequestedGrid) {
  const HttpResult r = analysis("bode", R"({"controller":"errc_ltc","ke_ratios":[1,2],
      "w_min_rad_s":0.5,"w_max_rad_s":20000,"points":300,"discrete":true,"sensor_lags":true})");
  ASSERT_EQ(r.status, 200u) << r.body;
  AnalysisRequest want = request("bode", "errc_ltc");
  want.ke_ratios = {1.0, 2.0};
  want.w_min_rad_s = 0.5;
  want.w_max_rad_s = 20000.0;
  want.points = 300;
  want.discrete = true;
  want.sensor_lags = true;
  EXPECT_EQ(r.body, expected(want));
  const auto v = json::parse(r.body);
  EXPECT_DOUBLE_EQ(v.at("period_s").to_number<double>(), 125e-6);
  const auto& curves = v.at("curves").as_array();
  ASSERT_EQ(curves.size(), 2u);
  for (const auto& c : curves) {
    const auto& w = c.at("omega_rad_s").as_array();
    ASSERT_EQ(w.size(), 300u);
    EXPECT_DOUBLE_EQ(w.front().to_number<double>(), 0.5);
    EXPECT_NEAR(w.back().to_number<double>(), 20000.0, 1e-9);
    EXPECT_EQ(c.at("magnitude_dB").as_array().size(), 300u);
  }
  // Another builtin profile by name.
  EXPECT_EQ(analysis("bode", R"({"controller":"dob","profile":"printed","points":20})").status,
            200u);
}

// (2.8): the TTC with MNC on a free load back-drives like the bare load, |G_bf| -> 1/J_ln.
TEST_F(AnalysisApi, DrivabilityOfTtcMncTendsToTheIdeal) {
  const HttpResult r = analysis("drivability", R"({"controller":"ttc_mnc","free_load":true,
      "w_min_rad_s":0.015625,"w_max_rad_s":1000,"points":50,"discrete":true})");
  ASSERT_EQ(r.status, 200u) << r.body;
  AnalysisRequest want = request("drivability", "ttc_mnc");
  want.free_load = true;
  want.w_min_rad_s = 0.015625;
  want.w_max_rad_s = 1000.0;
  want.points = 50;
  want.discrete = true;
  EXPECT_EQ(r.body, expected(want));
  const auto v = json::parse(r.body);
  const double ideal_db = 20.0 * std::log10(1.0 / 0.1552);
  EXPECT_NEAR(v.at("ideal").at("G_bf").at("magnitude_dB").to_number<double>(), ideal_db, 1e-9);
  const auto& gbf = v.at("results").at(0).at("functions").at("G_bf");
  EXPECT_NEAR(gbf.at("low_frequency_dB").to_number<double>(), ideal_db, 1e-3);
  // Negative at low frequency (tau_l^ext opposes positive motion, rt_core/core/types.hpp).
  EXPECT_NEAR(gbf.at("phase_deg").at(0).to_number<double>(), 180.0, 0.1);
}

TEST_F(AnalysisApi, PolesAndRobustnessAreTheSharedDocument) {
  HttpResult r = analysis("poles", R"({"controller":"dob","discrete":true})");
  ASSERT_EQ(r.status, 200u) << r.body;
  AnalysisRequest want = request("poles", "dob");
  want.discrete = true;
  EXPECT_EQ(r.body, expected(want));
  const auto p = json::parse(r.body).at("results").at(0);
  EXPECT_EQ(p.at("poles").as_array().size(), 5u);  // 4 plant + 1 DOB
  EXPECT_EQ(p.at("closed_loop").as_string(), "marginal");

  // (4.47)-(4.49): the ERRC's small-gain condition holds over the sweep of Table 4.2.
  r = analysis("robustness", R"({"controller":"errc_ltc","points":300})");
  ASSERT_EQ(r.status, 200u) << r.body;
  want = request("robustness", "errc_ltc");
  want.points = 300;
  EXPECT_EQ(r.body, expected(want));
  const json::value v = json::parse(r.body);
  const auto& res = v.at("results").as_array();
  ASSERT_EQ(res.size(), 7u);
  for (const auto& x : res) EXPECT_TRUE(x.at("holds").as_bool()) << x;
}

// A loop not stable at K_en is a result of ke-boundary (200), not a bad request.
TEST_F(AnalysisApi, KeBoundaryOfAMarginalLoopIsAResult) {
  const HttpResult r = analysis("ke-boundary", R"({"controller":"dob"})");
  ASSERT_EQ(r.status, 200u) << r.body;
  EXPECT_EQ(r.body, expected(request("ke-boundary", "dob")));
  const auto v = json::parse(r.body);
  EXPECT_EQ(v.at("closed_loop_at_nominal").as_string(), "marginal");
  EXPECT_FALSE(v.at("stable_range_found").as_bool());
}

// |G(j w)| e^(j phase) of a response document's curve i.
std::complex<double> point(const json::value& curve, std::size_t i) {
  const double db = curve.at("magnitude_dB").at(i).to_number<double>();
  const double ph = curve.at("phase_deg").at(i).to_number<double>() * std::numbers::pi / 180.0;
  return std::polar(std::pow(10.0, db / 20.0), ph);
}

// The command response of the uncontrolled joint ("none": ref = i_q^ref) against K_e = K_en,
// from (2.9) and (2.65) with the environment spring:
//   tau_s / i_q = K_t K_s / R_g (J_l s^2 + K_e) /
//                 ((J_m s^2 + D_m s)(J_l s^2 + K_s + K_e) + K_s / R_g^2 (J_l s^2 + K_e)),
// DC gain K_t R_g; with the current loop w_c / (s + w_c) the same times that lag.
TEST_F(AnalysisApi, ResponseOfThePlantIsItsClosedFormWithAndWithoutTheCurrentLag) {
  const PlantParams p = load_profile("default").plant;
  const double ke = p.Ke_Nm_rad, wc = 2000.0;
  const auto closed_form = [&](std::complex<double> s) {
    return p.Kt_Nm_A * p.Ks_Nm_rad / p.Rg * (p.Jl_kgm2 * s * s + ke) /
           ((p.Jm_kgm2 * s * s + p.Dm_Nms_rad * s) * (p.Jl_kgm2 * s * s + p.Ks_Nm_rad + ke) +
            p.Ks_Nm_rad / (p.Rg * p.Rg) * (p.Jl_kgm2 * s * s + ke));
  };
  for (const bool lag : {false, true}) {
    const std::string body =
        std::string(R"({"controller":"none","w_max_rad_s":10000,"points":24)") +
        (lag ? R"(,"current_bandwidth_rad_s":2000})" : "}");
    const HttpResult r = analysis("response", body);
    ASSERT_EQ(r.status, 200u) << r.body;
    AnalysisRequest want = request("response", "none");
    want.w_max_rad_s = 10000.0;
    want.points = 24;
    if (lag) want.current_bandwidth_rad_s = wc;
    EXPECT_EQ(r.body, expected(want));
    const auto v = json::parse(r.body);
    EXPECT_EQ(v.at("input").as_string(), "ref");
    EXPECT_EQ(v.at("output").as_string(), "plant.tau_s_true_Nm");
    const auto& c = v.at("results").at(0);
    EXPECT_NEAR(c.at("dc_gain").to_number<double>(), p.Kt_Nm_A * p.Rg, 1e-9 * p.Kt_Nm_A * p.Rg);
    const auto& w = c.at("omega_rad_s").as_array();
    ASSERT_EQ(w.size(), 24u);
    for (std::size_t i = 0; i < w.size(); ++i) {
      const std::complex<double> s(0.0, w[i].to_number<double>());
      const std::complex<double> expected_h = closed_form(s) * (lag ? wc / (s + wc) : 1.0);
      EXPECT_LT(std::abs(point(c, i) - expected_h), 1e-6 * std::abs(expected_h))
          << (lag ? "with" : "without") << " the current lag at " << s.imag() << " rad/s";
    }
  }
}

// (2.10)-(2.11) through the response kind: tau_l^ext -> a_l of the DOB on a free load.
TEST_F(AnalysisApi, ResponseReproducesTheDobBackForwardDrivability_2_10) {
  const HttpResult r = analysis("response", R"({"controller":"dob","options":{"g_dm_rad_s":500},
      "free_load":true,"input":"tau_ext_in_Nm","output":"plant.a_l_true_rad_s2",
      "w_max_rad_s":10000,"points":24})");
  ASSERT_EQ(r.status, 200u) << r.body;
  const PlantParams p = load_profile("default").plant;
  const double g = 500.0, Jm = p.Jm_kgm2, Jl = p.Jl_kgm2, Ks = p.Ks_Nm_rad, Rg = p.Rg,
               Dm = p.Dm_Nms_rad;
  const json::value doc = json::parse(r.body);
  const auto& c = doc.at("results").at(0);
  const auto& w = c.at("omega_rad_s").as_array();
  ASSERT_EQ(w.size(), 24u);
  for (std::size_t i = 0; i < w.size(); ++i) {
    const std::complex<double> s(0.0, w[i].to_number<double>());
    const std::complex<double> den = s * s * s + (g + Dm / Jm) * s * s +
                                     Ks * (1.0 / (Jm * Rg * Rg) + 1.0 / Jl) * s +
                                     Ks / Jl * (g + Dm / Jm);  // (2.11)
    const std::complex<double> gbf =
        -s / Jl * (s * s + (g + Dm / Jm) * s + Ks / (Jm * Rg * Rg)) / den;  // (2.10)
    EXPECT_LT(std::abs(point(c, i) - gbf), 1e-6 * std::abs(gbf)) << s.imag() << " rad/s";
  }
}

// The ERRC's command response tau_l^cmd -> tau_s through the API and the command line: the same
// document; the integral action makes the DC gain exactly 1 (as (4.16) at s = 0).
TEST_F(AnalysisApi, ErrcLtcCommandResponseIsTheCliDocument) {
  const HttpResult r = analysis("response", R"({"controller":"errc_ltc","points":200})");
  ASSERT_EQ(r.status, 200u) << r.body;
  const auto cli = test::run_command(std::string(JOINTRIG_CLI_PATH) +
                                     " --json analyze --controller errc_ltc --what response "
                                     "--points 200 2>/dev/null");
  ASSERT_EQ(cli.status, 0) << cli.out;
  EXPECT_EQ(json::parse(cli.out), json::parse(r.body));
  const json::value doc = json::parse(r.body);
  const auto& c = doc.at("results").at(0);
  EXPECT_NEAR(c.at("dc_gain").to_number<double>(), 1.0, 1e-9);
  EXPECT_FALSE(c.at("bandwidth_rad_s").is_null());
}

TEST_F(AnalysisApi, DesignIsTheDesignDocument) {
  const HttpResult r =
      analysis("design", R"({"controller":"errc_ltc","options":{"Ken_Nm_rad":5184}})");
  ASSERT_EQ(r.status, 200u) << r.body;
  ControllerSpec spec;
  spec.type = "errc_ltc";
  spec.options["Ken_Nm_rad"] = 5184.0;
  const RigProfile profile = load_profile("default");
  EXPECT_EQ(r.body, json_text(design_document(design_controller(spec, profile.plant), profile)));
  expect_bad("design", R"({"controller":"dob","options":{"g_dm_rad_s":-1}})", "options.g_dm_rad_s");
  expect_bad("design", R"({"controller":"ttc_mnc","poles_rad_s":[1]})", "poles_rad_s");
  // Poles for a controller that places none are a 400 too, not silently ignored.
  expect_bad("design", R"({"controller":"errc_ltc","poles_rad_s":[300,300,300]})", "poles_rad_s");
  // Every gain and frequency has its unit.
  const auto doc = json::parse(r.body).as_object();
  EXPECT_EQ(doc.at("units").at("Ki").as_string(), "(rad/s)/(N m s)");
  EXPECT_EQ(doc.at("units").at("omega_re_errc_rad_s").as_string(), "rad/s");
}

// "plant": "sim" closes the loop around the simulated rig's plant (the default profile's [sim]:
// D_s = 2, D_e = 1, J_l + J_d = 0.1552), which keeps rrc_ltc stable at 5.5 K_en (Fig. 2.20 is
// unstable on the nominal plant); the document is the CLI's `--plant sim`.
TEST_F(AnalysisApi, PlantSimIsTheSimulatedRigsPlant) {
  const char* body = R"({"controller":"rrc_ltc","discrete":true,"ke_ratios":[5.5],"plant":"sim"})";
  const HttpResult r = analysis("poles", body);
  ASSERT_EQ(r.status, 200u) << r.body;
  AnalysisRequest want = request("poles", "rrc_ltc");
  want.discrete = true;
  want.ke_ratios = {5.5};
  want.plant = "sim";
  EXPECT_EQ(r.body, expected(want));
  const json::value d = json::parse(r.body);
  EXPECT_EQ(d.at("plant").as_string(), "sim");
  const auto& m = d.at("plant_model");
  EXPECT_DOUBLE_EQ(m.at("Ds_Nms_rad").as_double(), 2.0);
  EXPECT_DOUBLE_EQ(m.at("De_Nms_rad").as_double(), 1.0);
  EXPECT_NEAR(m.at("Jl_kgm2").as_double(), 0.1552, 1e-12);
  EXPECT_TRUE(m.at("torque_sensor_lag").as_bool());
  EXPECT_DOUBLE_EQ(m.at("current_bandwidth_rad_s").as_double(), 12566.0);
  EXPECT_TRUE(d.at("results").at(0).at("stable").as_bool()) << d.at("results");
  const HttpResult nominal =
      analysis("poles", R"({"controller":"rrc_ltc","discrete":true,"ke_ratios":[5.5]})");
  ASSERT_EQ(nominal.status, 200u) << nominal.body;
  const json::value n = json::parse(nominal.body);
  EXPECT_EQ(n.at("plant").as_string(), "nominal");
  EXPECT_DOUBLE_EQ(n.at("plant_model").at("Ds_Nms_rad").as_double(), 0.0);
  EXPECT_FALSE(n.at("results").at(0).at("stable").as_bool()) << n.at("results");
}

TEST_F(AnalysisApi, BadRequestsAre400NamingTheField) {
  expect_bad("poles", R"({"controller":"dob","plant":"real"})", "plant");
  expect_bad("poles", R"({"controller":"dob","plant":3})", "plant");
  expect_bad("poles", R"({"controller":"dob","plant":"sim","sensor_lags":true})", "sensor_lags");
  expect_bad("poles", R"({"controller":"dob","plant":"sim","current_bandwidth_rad_s":100})",
             "current_bandwidth_rad_s");
  expect_bad("bode", R"({"controller":"dob","points":1})", "points");
  expect_bad("bode", R"({"controller":"dob","points":5001})", "points");
  expect_bad("bode", R"({"controller":"dob","points":2.5})", "points");
  expect_bad("bode", R"({"controller":"dob","points":"many"})", "points");
  expect_bad("bode", R"({"controller":"warp"})", "controller");
  expect_bad("bode", R"({"points":10})", "controller");
  expect_bad("bode", R"({"controller":7})", "controller");
  expect_bad("margins", R"({"controller":"dob","ke_ratios":[0]})", "ke_ratios");
  expect_bad("margins", R"({"controller":"dob","ke_ratios":[1,-2]})", "ke_ratios");
  expect_bad("margins", R"({"controller":"dob","ke_ratios":"1"})", "ke_ratios");
  expect_bad("margins", R"({"controller":"dob","ke_ratios":[1,2,3,4,5,6,7,8,9]})", "ke_ratios");
  expect_bad("margins", R"({"controller":"dob","ke_ratios":[2],"free_load":true})", "free_load");
  expect_bad("bode", R"({"controller":"dob","profile":"nowhere"})", "profile");
  expect_bad("bode", R"({"controller":"dob","profile":"/etc/hostname"})", "profile");
  expect_bad("bode", R"({"controller":"dob","profile":3})", "profile");
  expect_bad("bode", R"({"controller":"dob","w_min_rad_s":100,"w_max_rad_s":10})", "w_max_rad_s");
  expect_bad("bode", R"({"controller":"dob","w_min_rad_s":0})", "w_min_rad_s");
  expect_bad("bode", R"({"controller":"dob","discrete":true,"w_max_rad_s":1e6})", "w_max_rad_s");
  expect_bad("bode", R"({"controller":"dob","discrete":"yes"})", "discrete");
  expect_bad("bode", R"({"controller":"dob","cut":"nowhere"})", "cut");
  expect_bad("bode", R"({"controller":"dob","options":{"g_dm_rad_s":-1}})", "options.g_dm_rad_s");
  expect_bad("bode", R"({"controller":"dob","options":{"g_dm_rad_s":"fast"}})",
             "options.g_dm_rad_s");
  expect_bad("bode", R"({"controller":"dob","pionts":10})", "pionts");
  // 0 or empty is a value, not "unset" (the default is the field left out).
  expect_bad("bode", R"({"controller":"dob","w_max_rad_s":0})", "w_max_rad_s");
  expect_bad("bode", R"({"controller":"dob","w_max_rad_s":-10})", "w_max_rad_s");
  expect_bad("bode", R"({"controller":"dob","current_bandwidth_rad_s":0})",
             "current_bandwidth_rad_s");
  expect_bad("bode", R"({"controller":"dob","current_bandwidth_rad_s":true})",
             "current_bandwidth_rad_s");
  expect_bad("bode", R"({"controller":"dob","torque_sensor_lag":1})", "torque_sensor_lag");
  expect_bad("bode", R"({"controller":"dob","ke_ratios":[]})", "ke_ratios");
  expect_bad("bode", R"({"controller":"dob","cut":""})", "cut");
  expect_bad("response", R"({"controller":"dob","input":"nowhere"})", "input");
  expect_bad("response", R"({"controller":"dob","output":"plant.nowhere"})", "output");
  expect_bad("response", R"({"controller":"dob","output":7})", "output");
  expect_bad("margins", R"({"controller":"dob","output":"plant.tau_s_Nm"})", "output");
  expect_bad("ke-boundary", R"({"controller":"rrc_ltc","ke_min":2})", "ke_min");
  expect_bad("ke-boundary", R"({"controller":"rrc_ltc","ke_max":1e999})", "ke_max");

  const HttpResult unknown = analysis("nyquist", R"({"controller":"dob"})");
  EXPECT_EQ(unknown.status, 404u) << unknown.body;
  const std::string message(json::parse(unknown.body).at("error").at("message").as_string());
  for (const std::string& kind : analysis_kinds()) {
    EXPECT_NE(message.find(kind), std::string::npos) << message;
  }
  EXPECT_EQ(call("POST", "/api/v1/analysis/bode", R"({"controller":"dob"})", "").status, 401u);
  EXPECT_EQ(call("POST", "/api/v1/analysis/bode", R"({"controller":"dob"})", "jtr_0").status, 401u);
}

// An frf plan: `controller` pushed by a 1 ... 300 Hz multisine of the disturbance actuator for
// 8.5 s in `environment`, its G_bf measured from 0.5 s in 8192-sample segments.
std::string multisine_push(const std::string& controller, const std::string& environment) {
  return R"({"type":"frf","controller":{"type":")" + controller + R"("},"rig":{"environment":)" +
         environment + R"(},"duration_s":8.5,
    "reference":{"type":"constant","value":0.0},
    "disturbance":{"type":"multisine","amplitude":1.0,"f_min_hz":1.0,"f_max_hz":300.0,
                   "period_s":1.024,"start_s":0.0},
    "metrics":{"input":"disturbance","start_s":0.5,"f_min_hz":2.0,"f_max_hz":200.0,
               "segment":8192,"window":"rectangular","min_coherence":0.8}})";
}

// Wrapped difference of two angles [deg].
double angle_diff_deg(double a, double b) {
  return std::remainder(a - b, 360.0);
}

double at(const json::value& v, const char* a, const char* b, std::size_t i) {
  return v.at(a).at(b).at(i).to_number<double>();
}

// A multisine push on the free load, 1.5 ... 300 Hz: the run's measured G_bf = a_l / tau_l^ext
// and the analytic one of its ttc_mnc agree from 1 to 50 Hz wherever the coherence is high. The
// analytic model is the nominal linear plant: it leaves out the velocity estimate's delay and the
// accelerometer's 1 kHz lag (together ~7 deg at 50 Hz) and the Coulomb friction, and the phase
// falls by ~160 deg within 5 Hz at the anti-resonance, so the phase is held to 15 deg. Within
// 3 Hz of the anti-resonance (the analytic minimum near 34 Hz, |G_bf| ~ 1 m^-2 kg^-1) the sensor
// noise scatters the estimate by up to ~1.7 dB from bin to bin, alternating in sign; elsewhere
// the curves agree to 0.75 dB (measured: 0.4 dB).
TEST_F(AnalysisApi, FrfOfADisturbanceMultisineMatchesTheAnalyticCurve) {
  const json::value f = completed_frf(multisine_push("ttc_mnc", R"({"mode":"none"})"));
  ASSERT_TRUE(f.at("analytic").is_object()) << f;
  const auto& w = f.at("w_rad_s").as_array();
  ASSERT_EQ(f.at("analytic").at("mag_db").as_array().size(), w.size());
  ASSERT_EQ(f.at("analytic").at("phase_deg").as_array().size(), w.size());
  const auto hz_at = [&](std::size_t i) {
    return w[i].to_number<double>() / (2.0 * std::numbers::pi);
  };
  std::size_t dip = 0;
  for (std::size_t i = 0; i < w.size(); ++i) {
    if (hz_at(i) > 20.0 && hz_at(i) < 50.0 &&
        (dip == 0 || at(f, "analytic", "mag_db", i) < at(f, "analytic", "mag_db", dip))) {
      dip = i;
    }
  }
  ASSERT_NEAR(hz_at(dip), 34.0, 2.0);
  std::size_t compared = 0;
  for (std::size_t i = 0; i < w.size(); ++i) {
    const double hz = hz_at(i);
    if (hz > 50.0 || at(f, "measured", "coherence", i) < 0.99) continue;
    ++compared;
    const double tolerance_db = std::abs(hz - hz_at(dip)) < 3.0 ? 2.0 : 0.75;
    EXPECT_NEAR(at(f, "measured", "mag_db", i), at(f, "analytic", "mag_db", i), tolerance_db) << hz;
    EXPECT_NEAR(at(f, "measured", "phase_deg", i), at(f, "analytic", "phase_deg", i), 15.0) << hz;
  }
  // The plan's 8192-sample segments hold one period of the multisine each: 0.98 Hz bins, one
  // per line of the multisine, from 1.95 Hz (the 0.98 Hz bin is below the 1 Hz of the answer).
  EXPECT_GT(compared, 45u);
  // At the lowest frequency, 1.95 Hz, the analytic curve is the ideal -1/J_ln to 0.05 dB and
  // the measurement to 0.2 dB.
  const double ideal = f.at("ideal_mag_db").to_number<double>();
  EXPECT_NEAR(ideal, 20.0 * std::log10(1.0 / 0.1552), 1e-9);
  EXPECT_NEAR(w[0].to_number<double>(), 2.0 * std::numbers::pi * 2.0 * 8000.0 / 8192.0, 1e-9);
  EXPECT_NEAR(at(f, "analytic", "mag_db", 0), ideal, 0.05);
  EXPECT_NEAR(at(f, "measured", "mag_db", 0), ideal, 0.2);
  EXPECT_NEAR(angle_diff_deg(at(f, "analytic", "phase_deg", 0), 180.0), 0.0, 2.0);
  EXPECT_NEAR(angle_diff_deg(at(f, "measured", "phase_deg", 0), 180.0), 0.0, 3.0);
}

// GET /frf of an frf run is the estimate of its metrics, from the same records cut by the same
// rule (the plan's start_s, segment and window): over the metrics' band the two agree bin for
// bin, in frequency, magnitude and coherence (G_bf = -a_l / tau_d has the magnitude of a_l /
// tau_d).
TEST_F(AnalysisApi, FrfOfAnFrfRunIsTheEstimateOfItsMetrics) {
  const std::string id = completed(multisine_push("ttc_mnc", R"({"mode":"none"})"));
  const HttpResult fr = call("GET", "/api/v1/experiments/" + id + "/frf", {}, *viewer_);
  ASSERT_EQ(fr.status, 200u) << fr.body;
  const HttpResult mr = call("GET", "/api/v1/experiments/" + id + "/metrics", {}, *viewer_);
  ASSERT_EQ(mr.status, 200u) << mr.body;
  const json::value f = json::parse(fr.body);
  const json::value m = json::parse(mr.body);
  const auto& hz = m.at("frequency_hz").as_array();
  ASSERT_GT(hz.size(), 100u);
  const auto& w = f.at("w_rad_s").as_array();
  std::size_t j = 0;  // the /frf bin of hz[0]
  while (j < w.size() &&
         w[j].to_number<double>() / (2.0 * std::numbers::pi) < hz[0].to_number<double>() - 1e-9) {
    ++j;
  }
  ASSERT_LE(j + hz.size(), w.size());
  for (std::size_t i = 0; i < hz.size(); ++i, ++j) {
    EXPECT_NEAR(w[j].to_number<double>() / (2.0 * std::numbers::pi), hz[i].to_number<double>(),
                1e-9);
    EXPECT_NEAR(at(f, "measured", "mag_db", j), m.at("magnitude_db").at(i).to_number<double>(),
                1e-9)
        << hz[i];
    EXPECT_NEAR(at(f, "measured", "coherence", j), m.at("coherence").at(i).to_number<double>(),
                1e-12)
        << hz[i];
  }
}

// The back-drive test of rigs/plans/backdrive.json (one 10 ms, 5 N m push in a 2 s record): its
// Hann-windowed 0.256 s segments give 3.9 Hz bins, too coarse for the anti-resonance near 33 Hz
// (the ideal linear rig's estimate misses it by the same 2.6 dB), so the curves are held to 1 dB
// below 25 Hz and to 2.5 dB up to 50 Hz.
TEST_F(AnalysisApi, FrfOfTheBackdrivePlanMatchesTheAnalyticCurve) {
  const json::value f = completed_frf(
      read_file(std::string(JOINTRIG_SOURCE_DIR_PATH) + "/rigs/plans/backdrive.json"));
  ASSERT_TRUE(f.at("analytic").is_object()) << f;
  const auto& w = f.at("w_rad_s").as_array();
  std::size_t compared = 0;
  for (std::size_t i = 0; i < w.size(); ++i) {
    const double hz = w[i].to_number<double>() / (2.0 * std::numbers::pi);
    if (hz > 50.0 || at(f, "measured", "coherence", i) < 0.99) continue;
    ++compared;
    EXPECT_NEAR(at(f, "measured", "mag_db", i), at(f, "analytic", "mag_db", i),
                hz < 25.0 ? 1.0 : 2.5)
        << hz;
    EXPECT_NEAR(at(f, "measured", "phase_deg", i), at(f, "analytic", "phase_deg", i), 15.0) << hz;
  }
  EXPECT_GE(compared, 11u);  // 3.9 ... 46.9 Hz but for the 3.9 Hz bin (coherence 0.9896)
  EXPECT_NEAR(w[0].to_number<double>(), 2.0 * std::numbers::pi * 8000.0 / 2048.0, 1e-9);
}

// The ERRC pushed by the multisine against a bilateral spring of 2 K_en: the analytic curve is
// the loop at K_e / K_en = 2. Below ~7 Hz the load barely moves and the noise lowers the
// coherence; above, measured and analytic agree to 0.6 dB and 4.3 deg (as run).
TEST_F(AnalysisApi, FrfAgainstABilateralSpringUsesItsStiffnessRatio) {
  const json::value f =
      completed_frf(multisine_push("errc_ltc", R"({"mode":"bilateral","Ke_Nm_rad":5184.0})"));
  ASSERT_TRUE(f.at("analytic").is_object()) << f;
  EXPECT_NE(std::string(f.at("analytic_model").as_string()).find("2.000000 K_en"),
            std::string::npos)
      << f.at("analytic_model");
  const auto& w = f.at("w_rad_s").as_array();
  std::size_t compared = 0;
  for (std::size_t i = 0; i < w.size(); ++i) {
    const double hz = w[i].to_number<double>() / (2.0 * std::numbers::pi);
    if (hz < 2.0 || hz > 50.0 || at(f, "measured", "coherence", i) < 0.99) continue;
    ++compared;
    EXPECT_NEAR(at(f, "measured", "mag_db", i), at(f, "analytic", "mag_db", i), 1.0) << hz;
    EXPECT_NEAR(at(f, "measured", "phase_deg", i), at(f, "analytic", "phase_deg", i), 6.0) << hz;
  }
  EXPECT_GT(compared, 35u);  // of the 49 bins from 2 to 50 Hz in the plan's 0.98 Hz (as run: 40)
}

// The profile's own environment is a unilateral wall, which has no linear model.
TEST_F(AnalysisApi, FrfOnAUnilateralWallHasNoAnalyticCurve) {
  json::value plan =
      json::parse(read_file(std::string(JOINTRIG_SOURCE_DIR_PATH) + "/rigs/plans/backdrive.json"));
  plan.as_object().erase("rig");
  // ttc_mnc is unstable in contact with the wall (the pre-run check refuses it); rrc_ltc is not.
  plan.as_object()["controller"] = {{"type", "rrc_ltc"}};
  const json::value f = completed_frf(json::serialize(plan));
  EXPECT_TRUE(f.at("analytic").is_null()) << f.at("analytic_model");
  EXPECT_NE(std::string(f.at("analytic_model").as_string()).find("unilateral"), std::string::npos);
  EXPECT_FALSE(f.at("measured").at("mag_db").as_array().empty());
}

}  // namespace
}  // namespace jointrig
