#include "daemon/plan/plan.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <set>

#include "daemon/plan/json_schema.hpp"
#include "rigs/sim/sim_config.hpp"
#include "rt_core/controllers/controller.hpp"

namespace jointrig {
namespace {

namespace json = boost::json;

const char* kStep = R"({
  "type": "step",
  "controller": {"type": "ttc_mnc", "options": {"g_dm_rad_s": 500}},
  "rig": {"seed": 3, "environment": {"mode": "bilateral", "Ke_Nm_rad": 1000}},
  "duration_s": 0.5,
  "reference": {"type": "step", "amplitude": 4.0, "start_s": 0.1},
  "metrics": {"output": "tau_s_Nm"}
})";

// Parses `text` after replacing the JSON at `pointer` by `value` (or removing it if empty).
std::string field_error(const std::string& pointer, const std::string& value,
                        const char* base = kStep) {
  json::value v = json::parse(base);
  const auto slash = pointer.rfind('/');
  std::error_code ec;
  json::value* parent = v.find_pointer(pointer.substr(0, slash), ec);
  const std::string key = pointer.substr(slash + 1);
  if (value.empty()) {
    parent->as_object().erase(key);
  } else {
    parent->as_object()[key] = json::parse(value);
  }
  try {
    check_plan(*plan_from_json(v), load_profile("default"));
  } catch (const PlanError& e) {
    return e.what();
  }
  return "valid";
}

TEST(Plan, ParsesIntoAnImmutablePlan) {
  const auto plan = parse_plan(kStep);
  EXPECT_EQ(plan->type, ExperimentType::step);
  EXPECT_EQ(plan->controller.type, "ttc_mnc");
  EXPECT_DOUBLE_EQ(plan->controller.options.at("g_dm_rad_s"), 500.0);
  EXPECT_DOUBLE_EQ(plan->reference(0.05), 0.0);
  EXPECT_DOUBLE_EQ(plan->reference(0.1), 4.0);
  ASSERT_EQ(plan->rig.size(), 3u);
  const SimConfig sim = sim_config_for(*plan, load_profile("default"));
  EXPECT_EQ(sim.seed, 3u);
  EXPECT_EQ(sim.environment.mode, EnvironmentMode::bilateral);
  EXPECT_DOUBLE_EQ(sim.environment.Ke_Nm_rad, 1000.0);
  EXPECT_NO_THROW(check_plan(*plan, load_profile("default")));
}

TEST(Plan, ErrorsNameTheField) {
  EXPECT_EQ(field_error("/type", R"("spin")"),
            R"(type: unknown type "spin" (known: step, backdrive, frf, contact, ke_sweep))");
  EXPECT_NE(
      field_error("/reference/amplitude", "-1e999").find("reference.amplitude: must be a finite"),
      std::string::npos);
  EXPECT_EQ(field_error("/duration_s", "-1"), "duration_s: must be > 0 (got -1)");
  EXPECT_EQ(field_error("/duration_s", ""), "duration_s: missing");
  EXPECT_NE(field_error("/reference/width_s", "1").find("reference.width_s: unknown field"),
            std::string::npos);
  EXPECT_NE(field_error("/bogus", "1").find("bogus: unknown field"), std::string::npos);
  EXPECT_EQ(field_error("/rig/environment/Ke_Nm_rad", "-5"),
            "rig.environment.Ke_Nm_rad: must be >= 0 (got -5)");
  EXPECT_NE(field_error("/rig/sensors", R"({"noise": 1})").find("rig.sensors.noise: unknown field"),
            std::string::npos);
  // The schema's enum of controllers answers first, listing them.
  EXPECT_NE(field_error("/controller/type", R"("pid")")
                .find(R"(controller.type: must be one of "none", "dob", "ltc_dob")"),
            std::string::npos);
  EXPECT_NE(field_error("/controller/options", R"({"wrong": 1})")
                .find("controller.options.wrong: unknown option"),
            std::string::npos);
  EXPECT_NE(field_error("/controller/options", R"({"g_dm_rad_s": -1})")
                .find("controller.options.g_dm_rad_s"),
            std::string::npos);
}

// A poles list for a controller that places none is an error naming poles_rad_s, not ignored.
TEST(Plan, PolesForAControllerThatPlacesNoneAreRejected) {
  const char* errc = R"({
    "type": "step",
    "controller": {"type": "errc_ltc", "poles_rad_s": [300, 300, 300]},
    "duration_s": 0.5,
    "reference": {"type": "step", "amplitude": 1.0, "start_s": 0.1}
  })";
  try {
    check_plan(*parse_plan(errc), load_profile("default"));
    FAIL() << "poles accepted for errc_ltc";
  } catch (const PlanError& e) {
    EXPECT_EQ(e.field(), "controller.poles_rad_s");
    EXPECT_EQ(std::string(e.what()), "controller.poles_rad_s: errc_ltc places no poles");
  }
  // The same plan without poles is valid, and ttc_mnc (which places three) takes them.
  EXPECT_EQ(field_error("/controller/poles_rad_s", "", errc), "valid");
  EXPECT_EQ(field_error("/controller/poles_rad_s", "[300, 320, 340]"), "valid");
}

TEST(Plan, AmplitudesBeyondTheProfileLimitsAreRejected) {
  EXPECT_EQ(
      field_error("/reference/amplitude", "45"),
      "reference.amplitude: peak 45 N m exceeds the profile's limits.torsion_torque_Nm = 30 N m");
  const char* backdrive = R"({"type": "backdrive", "controller": {"type": "ttc_mnc"},
    "duration_s": 1, "disturbance": {"type": "pulse", "amplitude": 5, "width_s": 0.01}})";
  EXPECT_EQ(field_error("/disturbance/amplitude", "-21", backdrive),
            "disturbance.amplitude: peak 21 N m exceeds the profile's limits.disturbance_torque_Nm "
            "= 20 N m");
  EXPECT_EQ(field_error("/disturbance", R"({"type": "ramp", "slope_per_s": 1})", backdrive),
            "disturbance: grows without bound (give a ramp a duration_s)");
}

TEST(Plan, TypeRulesAreChecked) {
  EXPECT_EQ(field_error("/reference", R"({"type": "constant", "value": 1})"),
            "reference.type: a step experiment needs a step reference");
  EXPECT_EQ(field_error("/reference/start_s", "0.6"),
            "reference.start_s: the step must come before duration_s");
  const char* contact = R"({"type": "contact", "controller": {"type": "force_impulse"},
    "rig": {"environment": {"mode": "bilateral"}}, "duration_s": 1,
    "disturbance": {"type": "pulse", "amplitude": 3, "width_s": 0.05}})";
  EXPECT_EQ(field_error("/name", R"("x")", contact).substr(0, 62),
            "rig.environment.mode: a contact experiment needs a unilateral ");
  const char* frf = R"({"type": "frf", "controller": {"type": "none"}, "duration_s": 1,
    "excitation": {"type": "chirp", "amplitude": 1, "f0_hz": 1, "f1_hz": 100, "duration_s": 1},
    "metrics": {"segment": 8192}})";
  EXPECT_EQ(field_error("/name", R"("x")", frf).substr(0, 36),
            "duration_s: must be at least 2.048 s");
  EXPECT_NE(field_error("/excitation/f0_hz", "0", frf).find("excitation.f0_hz"), std::string::npos);
  EXPECT_EQ(field_error("/metrics", R"({"output": "iq_A", "smoothing_s": 0.2})"),
            "metrics.smoothing_s: must be <= 0.1 (got 0.2)");
  EXPECT_NE(field_error("/recording", R"({"channels": ["tau_s_Nm", "nope"]})")
                .find("recording.channels[1]: unknown channel 'nope'"),
            std::string::npos);
}

TEST(Plan, NotJsonIsABadPlan) {
  EXPECT_THROW((void)parse_plan("{\"type\": "), PlanError);
}

// The rig overrides of the schema are exactly the keys of the [sim] table.
void collect(const json::object& props, const std::string& prefix, std::set<std::string>& out) {
  for (const auto& [k, v] : props) {
    const auto& o = v.as_object();
    if (const auto* sub = o.if_contains("properties")) {
      collect(sub->as_object(), prefix + std::string(k) + ".", out);
    } else {
      out.insert(prefix + std::string(k));
    }
  }
}

TEST(Plan, SchemaRigOverridesAreTheSimFields) {
  const JsonSchema s(plan_schema());
  const auto& rig = s.resolve("#/$defs/rig").as_object().at("properties").as_object();
  std::set<std::string> schema_keys;
  collect(rig, "", schema_keys);
  std::set<std::string> sim_keys;
  for (const auto& f : sim_fields()) sim_keys.emplace(f.key);
  EXPECT_EQ(schema_keys, sim_keys);
}

// Found by tests/fuzz/plan_fuzz. An frf plan exciting with a Schroeder multisine.
std::string multisine_plan(const std::string& f_min_hz, const std::string& f_max_hz,
                           const std::string& period_s) {
  return R"({"type": "frf", "controller": {"type": "none"}, "duration_s": 10,
             "excitation": {"type": "multisine", "amplitude": 1.0, "f_min_hz": )" +
         f_min_hz + R"(, "f_max_hz": )" + f_max_hz + R"(, "period_s": )" + period_s + "}}";
}

std::string parse_error(const std::string& text) {
  try {
    (void)parse_plan(text);
  } catch (const PlanError& e) {
    return e.what();
  }
  return "valid";
}

// The dashboard offers the controller as a drop-down of the schema's enum: it must be the
// registry's list, in its order, and a plan naming another controller is refused by the schema.
TEST(Plan, SchemaControllerEnumIsTheRegistry) {
  const JsonSchema s(plan_schema());
  const auto& type = s.resolve("#/$defs/controller").as_object().at("properties").at("type");
  ASSERT_TRUE(type.as_object().contains("enum"));
  std::vector<std::string> listed;
  for (const auto& v : type.at("enum").as_array()) listed.emplace_back(v.as_string());
  EXPECT_EQ(listed, controller_types());
  EXPECT_NE(parse_error(R"({"type": "step", "controller": {"type": "warp"}, "duration_s": 1,
                           "reference": {"type": "step", "amplitude": 1}})")
                .find("controller.type"),
            std::string::npos);
}

TEST(Plan, RejectsAMultisineWhoseHarmonicIndexOverflows) {
  // f_max_hz / (1 / period_s) = 1e300 was cast to long (undefined behaviour).
  EXPECT_EQ(parse_error(multisine_plan("1e300", "1e300", "1.0")),
            "excitation.f_max_hz: f_max_hz * period_s must not exceed 65536");
}

TEST(Plan, RejectsAMultisineTooFineToMeasure) {
  // One tone at the 10^9th harmonic: its peak was measured from 1.6e10 samples (a hang).
  EXPECT_EQ(parse_error(multisine_plan("1000000", "1000000.5", "1000")),
            "excitation.f_max_hz: f_max_hz * period_s must not exceed 65536");
}

TEST(Plan, NamesTheSignalFieldOfAColonMessage) {
  // "signal.period_s: no harmonic ..." came out as "excitation.period_s:: no harmonic ...".
  EXPECT_EQ(parse_error(multisine_plan("1.2", "1.8", "1")),
            "excitation.period_s: no harmonic of 1/period_s in [f_min_hz, f_max_hz]");
}

TEST(Plan, ScalesAMultisineOfHighHarmonicsToItsPeak) {
  // Harmonics 1000..1010 of 0.1 Hz (the spectrum's first bin is not harmonic 1); the peak is
  // sampled here independently of the FFT the factory measures it with.
  const auto plan = parse_plan(multisine_plan("100", "101", "10"));
  ASSERT_EQ(plan->excitation_A.tones().size(), 11u);
  double peak = 0.0;
  for (int i = 0; i < 1'000'000; ++i) peak = std::max(peak, std::abs(plan->excitation_A(i * 1e-5)));
  EXPECT_NEAR(peak, 1.0, 0.01);
  EXPECT_GE(plan->excitation_A.peak_abs(), peak);
}

TEST(Plan, AcceptsAMultisineAtTheHarmonicLimit) {
  // 5000 tones up to the 65536th harmonic: measured in O(N log N), N = 2^20.
  const auto plan = parse_plan(multisine_plan("7567.125", "8192", "8"));
  EXPECT_EQ(plan->excitation_A.tones().size(), 5000u);
}

}  // namespace
}  // namespace jointrig
