#include "daemon/plan/plan.hpp"

#include <algorithm>
#include <cmath>

#include "daemon/plan/json_schema.hpp"
#include "daemon/plan_schema_embedded.hpp"
#include "rigs/rig_factory.hpp"

namespace jointrig {

namespace json = boost::json;

namespace {

const JsonSchema& schema() {
  static const JsonSchema s(json::parse(kPlanSchemaJson));
  return s;
}

double num(const json::object& o, std::string_view key, double fallback) {
  const auto* v = o.if_contains(key);
  return v == nullptr ? fallback : v->to_number<double>();
}

std::string str(const json::object& o, std::string_view key, const std::string& fallback) {
  const auto* v = o.if_contains(key);
  return v == nullptr ? fallback : std::string(v->as_string());
}

// "signal.width_s must be positive" from a Signal factory -> PlanError("<path>.width_s", ...).
[[noreturn]] void rethrow_signal_error(const std::invalid_argument& e, const std::string& path) {
  std::string what = e.what();
  const std::string prefix = "signal.";
  if (what.rfind(prefix, 0) == 0) {
    // "signal.period_s must ..." or "signal.period_s: no harmonic ...".
    const auto end = what.find_first_of(" :", prefix.size());
    const std::string param = what.substr(prefix.size(), end - prefix.size());
    const auto text = what.find_first_not_of(" :", end);
    throw PlanError(path + "." + param, text == std::string::npos ? "invalid" : what.substr(text));
  }
  throw PlanError(path, what);
}

Signal parse_signal(const json::value& v, const std::string& path) {
  const json::object& o = v.as_object();
  const std::string type(o.at("type").as_string());
  const double offset = num(o, "offset", 0.0);
  const double start = num(o, "start_s", 0.0);
  try {
    if (type == "constant") return Signal::constant(num(o, "value", 0.0) + offset);
    if (type == "step") return Signal::step(num(o, "amplitude", 0.0), start, offset);
    if (type == "pulse") {
      return Signal::pulse(num(o, "amplitude", 0.0), start, num(o, "width_s", 0.0), offset);
    }
    if (type == "square") {
      return Signal::square(num(o, "high", 0.0), num(o, "low", 0.0), num(o, "period_s", 0.0),
                            num(o, "duty", 0.5), start, offset);
    }
    if (type == "ramp") {
      return Signal::ramp(num(o, "slope_per_s", 0.0), start, num(o, "duration_s", 0.0), offset);
    }
    if (type == "chirp") {
      return Signal::chirp(num(o, "amplitude", 0.0), num(o, "f0_hz", 0.0), num(o, "f1_hz", 0.0),
                           start, num(o, "duration_s", 0.0), str(o, "sweep", "log") == "log",
                           offset);
    }
    if (type == "multisine") {
      return Signal::multisine_schroeder(num(o, "amplitude", 0.0), num(o, "f_min_hz", 0.0),
                                         num(o, "f_max_hz", 0.0), num(o, "period_s", 0.0), start,
                                         num(o, "duration_s", 0.0), offset);
    }
    if (type == "sequence") {
      std::vector<std::pair<double, Signal>> segments;
      const auto& list = o.at("segments").as_array();
      for (std::size_t i = 0; i < list.size(); ++i) {
        const std::string here = path + ".segments[" + std::to_string(i) + "]";
        const auto& seg = list[i].as_object();
        segments.emplace_back(seg.at("duration_s").to_number<double>(),
                              parse_signal(seg.at("signal"), here + ".signal"));
      }
      return Signal::sequence(std::move(segments));
    }
    if (type == "sum") {
      std::vector<Signal> terms;
      const auto& list = o.at("terms").as_array();
      for (std::size_t i = 0; i < list.size(); ++i) {
        terms.push_back(parse_signal(list[i], path + ".terms[" + std::to_string(i) + "]"));
      }
      return Signal::sum(std::move(terms));
    }
  } catch (const PlanError&) {
    throw;
  } catch (const std::invalid_argument& e) {
    rethrow_signal_error(e, path);
  }
  throw PlanError(path + ".type", "unknown signal type '" + type + "'");
}

void flatten_rig(const json::object& o, const std::string& prefix, std::vector<RigOverride>& out) {
  for (const auto& [k, v] : o) {
    const std::string key = prefix + std::string(k);
    if (v.is_object()) {
      flatten_rig(v.as_object(), key + ".", out);
      continue;
    }
    RigOverride r;
    r.key = key;
    if (v.is_bool()) {
      r.kind = RigOverride::Kind::boolean;
      r.boolean = v.get_bool();
    } else if (v.is_string()) {
      r.kind = RigOverride::Kind::string;
      r.text = std::string(v.as_string());
    } else {
      r.number = v.to_number<double>();
    }
    out.push_back(std::move(r));
  }
}

// The unit of a controller's reference, from Design::reference ("tau_s^ref [N m]" -> "N m").
std::string reference_unit(const Design& d) {
  const auto open = d.reference.rfind('[');
  const auto close = d.reference.rfind(']');
  if (open == std::string::npos || close == std::string::npos || close < open) return "";
  return d.reference.substr(open + 1, close - open - 1);
}

// The field to name for a signal's size: its amplitude if it has one.
std::string size_field(const json::value& plan, const std::string& key) {
  const auto* s = plan.as_object().if_contains(key);
  if (s == nullptr || !s->is_object()) return key;
  for (const char* f : {"amplitude", "high", "value", "slope_per_s"}) {
    if (s->as_object().contains(f)) return key + "." + f;
  }
  return key;
}

void check_peak(const ExperimentPlan& plan, const std::string& key, const Signal& s, double limit,
                const std::string& limit_name, const std::string& unit) {
  const double peak = s.peak_abs();
  if (!std::isfinite(peak)) {
    throw PlanError(key, "grows without bound (give a ramp a duration_s)");
  }
  if (peak > limit) {
    char text[160];
    std::snprintf(text, sizeof text, "peak %.6g %s exceeds the profile's %s = %.6g %s", peak,
                  unit.c_str(), limit_name.c_str(), limit, unit.c_str());
    throw PlanError(size_field(plan.source, key), text);
  }
}

}  // namespace

// An error from the controller registry or a loader, "field: message", as a PlanError.
[[noreturn]] void rethrow_field_error(const std::invalid_argument& e) {
  const std::string what = e.what();
  const auto colon = what.find(": ");
  if (colon != std::string::npos && what.find(' ') > colon) {
    throw PlanError(what.substr(0, colon), what.substr(colon + 2));
  }
  throw PlanError("plan", what);
}

PlantParams nominal_for_point(const PlantParams& nominal, const KeSweepPoint& p) {
  PlantParams n = nominal;
  n.Ke_Nm_rad = p.Ken_Nm_rad;  // the controllers' Ken_Nm_rad option defaults to it
  return n;
}

std::string_view to_string(ExperimentType t) {
  switch (t) {
    case ExperimentType::step:
      return "step";
    case ExperimentType::backdrive:
      return "backdrive";
    case ExperimentType::frf:
      return "frf";
    case ExperimentType::contact:
      return "contact";
    case ExperimentType::ke_sweep:
      return "ke_sweep";
  }
  return "step";
}

const json::value& plan_schema() {
  return schema().document();
}

std::shared_ptr<const ExperimentPlan> parse_plan(std::string_view text) {
  json::error_code ec;
  json::parse_options opt;
  const json::value v = json::parse(text, ec, {}, opt);
  if (ec) throw PlanError("plan", "not valid JSON (" + ec.message() + ")");
  return plan_from_json(v);
}

std::shared_ptr<const ExperimentPlan> plan_from_json(const json::value& v) {
  try {
    schema().validate(v);
  } catch (const SchemaError& e) {
    const std::string what = e.what();
    const std::string prefix = (e.path().empty() ? std::string("plan") : e.path()) + ": ";
    throw PlanError(e.path().empty() ? "plan" : e.path(), what.substr(prefix.size()));
  }
  auto plan = std::make_shared<ExperimentPlan>();
  ExperimentPlan& p = *plan;
  p.source = v;
  const json::object& o = v.as_object();
  const std::string type(o.at("type").as_string());
  for (const auto t : {ExperimentType::step, ExperimentType::backdrive, ExperimentType::frf,
                       ExperimentType::contact, ExperimentType::ke_sweep}) {
    if (type == to_string(t)) p.type = t;
  }
  p.name = str(o, "name", "");
  const json::object& c = o.at("controller").as_object();
  p.controller.type = std::string(c.at("type").as_string());
  if (const auto* opts = c.if_contains("options")) {
    for (const auto& [k, x] : opts->as_object())
      p.controller.options[std::string(k)] = x.to_number<double>();
  }
  if (const auto* poles = c.if_contains("poles_rad_s")) {
    for (const auto& x : poles->as_array())
      p.controller.poles_rad_s.push_back(x.to_number<double>());
  }
  if (const auto* rig = o.if_contains("rig")) flatten_rig(rig->as_object(), "", p.rig);
  if (const auto* safety = o.if_contains("safety")) {
    if (const auto* t = safety->as_object().if_contains("instability_trip")) {
      p.instability_trip = t->as_bool();
    }
  }
  if (const auto* v = o.if_contains("override_stability")) p.override_stability = v->as_bool();
  p.duration_s = o.at("duration_s").to_number<double>();
  if (const auto* r = o.if_contains("reference")) {
    p.reference = parse_signal(*r, "reference");
    p.has_reference = true;
    p.reference_type = std::string(r->as_object().at("type").as_string());
  }
  if (const auto* d = o.if_contains("disturbance")) {
    p.disturbance_Nm = parse_signal(*d, "disturbance");
    p.has_disturbance = true;
  }
  if (const auto* x = o.if_contains("excitation")) {
    p.excitation_A = parse_signal(*x, "excitation");
    p.has_excitation = true;
  }
  if (const auto* rec = o.if_contains("recording")) {
    const auto& r = rec->as_object();
    p.decimation = static_cast<std::size_t>(num(r, "decimation", 1.0));
    if (const auto* ch = r.if_contains("channels")) {
      for (const auto& x : ch->as_array()) p.channels.emplace_back(x.as_string());
    }
  }
  json::object m;
  if (const auto* mv = o.if_contains("metrics")) m = mv->as_object();
  p.step_output = str(m, "output", "");
  p.step_band = num(m, "band", 0.02);
  p.step_analysis_delay_s = num(m, "analysis_delay_s", 0.05);
  p.step_smoothing_s = num(m, "smoothing_s", 0.002);
  p.backdrive.low_min_hz = num(m, "low_min_hz", 0.5);
  p.backdrive.low_max_hz = num(m, "low_max_hz", 2.0);
  p.backdrive.max_hz = num(m, "max_hz", 200.0);
  p.backdrive.residual_delay_s = num(m, "residual_delay_s", 0.0);
  p.backdrive.residual_window_s = num(m, "residual_window_s", 0.25);
  p.frf.input = str(m, "input", "current") == "current" ? FrfInput::current : FrfInput::disturbance;
  p.frf.start_s = num(m, "start_s", 0.0);
  p.frf.f_min_hz = num(m, "f_min_hz", 10.0);
  p.frf.f_max_hz = num(m, "f_max_hz", 200.0);
  p.frf.segment = static_cast<std::size_t>(num(m, "segment", 8192.0));
  p.frf.window =
      str(m, "window", "hann") == "hann" ? SpectralWindow::hann : SpectralWindow::rectangular;
  p.frf.min_coherence = num(m, "min_coherence", 0.8);
  p.contact.hysteresis_rad = num(m, "hysteresis_rad", 2e-5);
  p.contact.rest_velocity_rad_s = num(m, "rest_velocity_rad_s", 0.01);
  if (const auto* pts = o.if_contains("points")) {
    for (const auto& x : pts->as_array()) {
      const auto& q = x.as_object();
      p.points.push_back(
          {q.at("Ke_Nm_rad").to_number<double>(), q.at("Ken_Nm_rad").to_number<double>()});
    }
  }
  if (const auto* ex = o.if_contains("expect")) {
    // The schema has checked the names (each type's metrics) and that the limits are numbers.
    for (const auto& [k, x] : ex->as_object()) {
      const std::string field = "expect." + std::string(k);
      try {
        p.expect.push_back({std::string(k), limits_from_json(x.as_object(), field)});
      } catch (const FieldError& e) {
        const std::string what = e.what();
        const std::string prefix = e.field() + ": ";
        throw PlanError(e.field(), what.rfind(prefix, 0) == 0 ? what.substr(prefix.size()) : what);
      }
    }
  }
  if (p.backdrive.low_max_hz <= p.backdrive.low_min_hz) {
    throw PlanError("metrics.low_max_hz", "must be above metrics.low_min_hz");
  }
  if (p.frf.f_max_hz <= p.frf.f_min_hz) {
    throw PlanError("metrics.f_max_hz", "must be above metrics.f_min_hz");
  }
  return plan;
}

SimConfig sim_config_for(const ExperimentPlan& plan, const RigProfile& profile) {
  try {
    return with_settings(profile.sim, plan.rig);
  } catch (const std::invalid_argument& e) {
    rethrow_field_error(e);
  }
}

std::string step_output_channel(const ExperimentPlan& plan, const Design& design) {
  if (!plan.step_output.empty()) return plan.step_output;
  const std::string& r = design.reference;
  struct Map {
    const char* symbol;
    const char* channel;
  };
  for (const Map m :
       {Map{"tau_s^", "tau_s_Nm"}, Map{"tau_l^", "tau_ext_est_Nm"}, Map{"tau^", "tau_ext_est_Nm"},
        Map{"P^", "impulse_s_Nms"}, Map{"omega_m^", "omega_m_rad_s"}, Map{"i_q^", "iq_A"}}) {
    if (r.rfind(m.symbol, 0) == 0) return m.channel;
  }
  throw PlanError("metrics.output",
                  "required for controller " + design.controller + " (its reference is " + r + ")");
}

std::shared_ptr<const ExperimentPlan> for_profile(const std::shared_ptr<const ExperimentPlan>& plan,
                                                  const RigProfile& profile) {
  auto bound = std::make_shared<ExperimentPlan>(*plan);
  bound->controller = profile_design(profile, plan->controller);
  return bound;
}

void check_plan(const ExperimentPlan& plan, const RigProfile& profile) {
  try {
    require_allowed(profile, plan.controller.type, "controller.type");
  } catch (const ProfileError& e) {
    std::string m = e.what();
    throw PlanError("controller.type", m.substr(m.find(": ") + 2));
  }
  const SimConfig sim = sim_config_for(plan, profile);
  const bool sweep = plan.type == ExperimentType::ke_sweep;
  if (sweep && plan.controller.options.count("Ken_Nm_rad") != 0) {
    throw PlanError("controller.options.Ken_Nm_rad", "is set by each of the points of a ke_sweep");
  }
  Design design;
  try {
    design = design_controller(plan.controller, profile.plant);
    for (const auto& p : plan.points) {
      (void)design_controller(plan.controller, nominal_for_point(profile.plant, p));
    }
  } catch (const std::invalid_argument& e) {
    rethrow_field_error(e);
  }
  const Limits& l = profile.limits;
  if (plan.has_reference) {
    const std::string unit = reference_unit(design);
    if (unit == "N m") {
      check_peak(plan, "reference", plan.reference, l.torsion_torque_Nm, "limits.torsion_torque_Nm",
                 unit);
    } else if (unit == "A") {
      check_peak(plan, "reference", plan.reference, l.current_A, "limits.current_A", unit);
    } else if (unit == "rad/s") {
      check_peak(plan, "reference", plan.reference, l.load_velocity_rad_s * profile.plant.Rg,
                 "limits.load_velocity_rad_s * Rg", unit);
    } else {
      check_peak(plan, "reference", plan.reference, std::numeric_limits<double>::max(), "", unit);
    }
  }
  if (plan.has_disturbance) {
    check_peak(plan, "disturbance", plan.disturbance_Nm, l.disturbance_torque_Nm,
               "limits.disturbance_torque_Nm", "N m");
  }
  if (plan.has_excitation) {
    check_peak(plan, "excitation", plan.excitation_A, l.current_A, "limits.current_A", "A");
  }
  const double ts = profile.period_s;
  switch (plan.type) {
    case ExperimentType::step:
    case ExperimentType::ke_sweep:
      if (plan.reference_type != "step") {
        throw PlanError("reference.type", "a " + std::string(to_string(plan.type)) +
                                              " experiment needs a step reference");
      }
      if (plan.reference.start_s() >= plan.duration_s) {
        throw PlanError("reference.start_s", "the step must come before duration_s");
      }
      (void)step_output_channel(plan, design);
      if (sweep && plan.points.size() * plan.duration_s > 120.0) {
        throw PlanError("points", "points x duration_s must not exceed 120 s");
      }
      break;
    case ExperimentType::backdrive:
      break;
    case ExperimentType::frf: {
      const bool current = plan.frf.input == FrfInput::current;
      if (current && !plan.has_excitation) {
        throw PlanError("excitation",
                        "missing: metrics.input \"current\" excites the motor current");
      }
      if (!current && !plan.has_disturbance) {
        throw PlanError("disturbance", "missing: metrics.input \"disturbance\" excites the load");
      }
      const double needed = plan.frf.start_s + 2.0 * static_cast<double>(plan.frf.segment) * ts;
      if (plan.duration_s < needed) {
        char text[120];
        std::snprintf(text, sizeof text, "must be at least %.4g s for two segments after start_s",
                      needed);
        throw PlanError("duration_s", text);
      }
      break;
    }
    case ExperimentType::contact:
      if (sim.effective().environment.mode != EnvironmentMode::unilateral) {
        throw PlanError("rig.environment.mode",
                        "a contact experiment needs a unilateral environment (and ideal = false)");
      }
      break;
  }
  if (!plan.channels.empty()) {
    const auto names = rig_recording_channels(profile);
    for (std::size_t i = 0; i < plan.channels.size(); ++i) {
      const auto& ch = plan.channels[i];
      const bool derived =
          ch == "tau_ext_est_Nm" || ch == "impulse_s_Nms" || ch == "impulse_ext_Nms";
      if (!derived && std::find(names.begin(), names.end(), ch) == names.end()) {
        std::string known;
        for (const auto& n : names) known += (known.empty() ? "" : ", ") + n;
        std::string message = "unknown channel '" + ch + "' (known: ";
        message += known;
        message += ", tau_ext_est_Nm, impulse_s_Nms, impulse_ext_Nms)";
        throw PlanError("recording.channels[" + std::to_string(i) + "]", message);
      }
    }
  }
}

}  // namespace jointrig
