#include "daemon/plan/analysis_document.hpp"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <numbers>
#include <tuple>
#include <utility>

#include "rt_core/analysis/drivability.hpp"
#include "rt_core/analysis/frequency_response.hpp"
#include "rt_core/analysis/joint_loop.hpp"
#include "rt_core/analysis/loop_cut.hpp"
#include "rt_core/analysis/margins.hpp"
#include "rt_core/analysis/robustness.hpp"
#include "rt_core/analysis/stability.hpp"
#include "rt_core/core/check.hpp"

namespace jointrig {

namespace {

using namespace jointrig::analysis;

// The K_e sweep of Tables 2.1 and 4.2, the default of robustness.
const std::vector<double> kTableSweep = {0.5, 1.0, 2.0, 3.0, 4.0, 5.0, 5.5};

// Defaults of response: the controller's reference to the true torsion torque.
const char* const kDefaultInput = "ref";
const char* const kDefaultOutput = "plant.tau_s_true_Nm";

// A drivability function whose largest |G| over the band is below this fraction of its ideal
// (2.8) is structurally zero (e.g. velocity_pi's G_b, rounding noise at -391 dB).
constexpr double kStructurallyZero = 1e-9;

// JSON has no infinity or NaN.
boost::json::value num(double x) {
  return std::isfinite(x) ? boost::json::value(x) : boost::json::value(nullptr);
}

boost::json::array arr(const std::vector<double>& v) {
  boost::json::array a;
  for (const double x : v) a.push_back(num(x));
  return a;
}

// Shortest text that reads back as the same double (CSV).
std::string exact(double x) {
  return format_number(x);
}

// Six significant digits (the command line's summary).
std::string brief(double x) {
  char buf[32];
  const auto r = std::to_chars(buf, buf + sizeof buf, x, std::chars_format::general, 6);
  return {buf, r.ptr};
}

double to_db(double magnitude) {
  return 20.0 * std::log10(magnitude);
}

// The request field of a design error's field: "controller.options.x" -> "options.x",
// "controller.poles_rad_s" -> "poles_rad_s", anything else ("controller.type", a design's own
// "errc.gamma2", none) -> "controller".
std::string design_field(const std::invalid_argument& e) {
  const auto* f = dynamic_cast<const FieldError*>(&e);
  const std::string prefix = "controller.";
  if (f == nullptr || f->field().rfind(prefix, 0) != 0) return "controller";
  std::string field = f->field().substr(prefix.size());
  if (field == "type" || field.empty()) return "controller";
  return field;
}

// "input: problem" -> AnalysisError("input", "problem") (rt_core's messages name the field).
AnalysisError field_error(const std::string& field, const std::invalid_argument& e) {
  std::string m = e.what();
  if (m.rfind(field + ": ", 0) == 0) m = m.substr(field.size() + 2);
  return {field, m};
}

class Analysis {
 public:
  Analysis(const AnalysisRequest& request, const RigProfile& profile, const AnalysisLimits& limits,
           AnalysisCsv csv)
      : r_(request), profile_(profile), with_csv_(csv == AnalysisCsv::yes) {
    const AnalysisRequest& r = r_;
    try {
      require_allowed(profile_, r.controller.type, "controller");
    } catch (const ProfileError& e) {
      std::string m = e.what();
      m = m.substr(m.find(": ") + 2);
      throw AnalysisError("controller", m);
    }
    if (!r.no_profile_design) r_.controller = profile_design(profile_, r.controller);
    const auto& kinds = analysis_kinds();
    if (std::find(kinds.begin(), kinds.end(), r.what) == kinds.end()) {
      std::string known;
      for (const auto& k : kinds) known += (known.empty() ? "" : ", ") + k;
      throw AnalysisError("what", "unknown analysis '" + r.what + "' (known: " + known + ")");
    }
    for (const double x : r.ke_ratios) {
      if (!std::isfinite(x) || x <= 0.0) {
        throw AnalysisError("ke_ratios", "must be positive and finite (got " + brief(x) + ")");
      }
    }
    if (limits.max_ke_ratios != 0 && r.ke_ratios.size() > limits.max_ke_ratios) {
      throw AnalysisError("ke_ratios", "at most " + std::to_string(limits.max_ke_ratios) +
                                           " ratios (got " + std::to_string(r.ke_ratios.size()) +
                                           ")");
    }
    if (r.free_load && !r.ke_ratios.empty()) {
      throw AnalysisError("free_load", "conflicts with {ke_ratios}");
    }
    if (r.free_load && r.what == "ke-boundary") {
      throw AnalysisError("free_load", "ke-boundary searches K_e itself");
    }
    if (!std::isfinite(r.w_min_rad_s) || r.w_min_rad_s <= 0.0) {
      throw AnalysisError("w_min_rad_s", "must be positive and finite");
    }
    period_s_ = r.discrete ? profile_.period_s : 0.0;
    if (r.delay_periods && (*r.delay_periods < 0 || *r.delay_periods > kMaxDelayPeriods)) {
      throw AnalysisError("delay_periods", "must be between 0 and " +
                                               std::to_string(kMaxDelayPeriods) + " (got " +
                                               std::to_string(*r.delay_periods) + ")");
    }
    if (r.delay_periods && *r.delay_periods > 0 && !r.discrete) {
      throw AnalysisError("delay_periods",
                          "needs {discrete}: a delay of whole periods has no continuous model");
    }
    delay_ = r.delay_periods.value_or(r.discrete ? profile_.delay_periods : 0);
    const double nyquist = std::numbers::pi / profile_.period_s;
    if (r.w_max_rad_s && !(*r.w_max_rad_s > 0.0)) {
      throw AnalysisError("w_max_rad_s", "must be positive (leave it out for the default)");
    }
    w_max_ = r.w_max_rad_s ? *r.w_max_rad_s : (r.discrete ? nyquist : 1e5);
    if (!std::isfinite(w_max_) || w_max_ <= r.w_min_rad_s) {
      throw AnalysisError(
          "w_max_rad_s", "must be finite and greater than {w_min_rad_s} (empty or inverted range)");
    }
    if (r.discrete && w_max_ > nyquist * (1.0 + 1e-12)) {
      throw AnalysisError("w_max_rad_s", "exceeds the Nyquist frequency " + brief(nyquist) +
                                             " rad/s of the profile's period with {discrete}");
    }
    if (r.points < 2) throw AnalysisError("points", "must be at least 2");
    if (limits.max_points != 0 && r.points > limits.max_points) {
      throw AnalysisError("points", "must be at most " + std::to_string(limits.max_points));
    }
    if (!(r.ke_min > 0.0 && r.ke_min < 1.0)) throw AnalysisError("ke_min", "must be in (0, 1)");
    if (!(r.ke_max > 1.0) || !std::isfinite(r.ke_max)) {
      throw AnalysisError("ke_max", "must be finite and greater than 1");
    }
    if (r.current_bandwidth_rad_s &&
        !(std::isfinite(*r.current_bandwidth_rad_s) && *r.current_bandwidth_rad_s > 0.0)) {
      throw AnalysisError("current_bandwidth_rad_s",
                          "must be positive and finite (leave it out for an ideal current loop)");
    }
    if (r.cut && r.cut->empty()) throw AnalysisError("cut", "must name a signal");
    for (const auto& [field, value] : {std::pair{"input", &r.input}, {"output", &r.output}}) {
      if (!*value) continue;
      if (r.what != "response") throw AnalysisError(field, "is only for response");
      if ((*value)->empty()) throw AnalysisError(field, "must name a signal");
    }
    try {
      (void)make_controller(r.controller, profile_.plant, profile_.period_s);
    } catch (const std::invalid_argument& e) {
      throw AnalysisError::of_design(e);
    }
    grid_ = logspace(r.w_min_rad_s, w_max_, r.points);
    model_.torque_sensor_lag = r.sensor_lags || r.torque_sensor_lag;
    model_.accelerometer_lag = r.sensor_lags || r.accelerometer_lag;
    model_.current_bandwidth_rad_s = r.current_bandwidth_rad_s.value_or(0.0);
    plant_ = profile_.plant;
    if (r.plant == "sim") {
      take_sim_plant();
    } else if (r.plant != "nominal") {
      throw AnalysisError("plant", "must be \"nominal\" or \"sim\" (got \"" + r.plant + "\")");
    }
  }

  AnalysisResult run() {
    boost::json::object d = document();
    return {std::move(d), std::move(text_), with_csv_ ? std::move(csv_) : std::string()};
  }

 private:
  boost::json::object document() {
    boost::json::object out{
        {"what", r_.what},          {"controller", r_.controller.type},
        {"profile", profile_.name}, {"discrete", r_.discrete},
        {"period_s", period_s_},    {"Ken_Nm_rad", nominal_ke(r_.controller, profile_.plant)},
        {"delay_periods", delay_}};
    boost::json::object spec{{"type", r_.controller.type}};
    boost::json::object opts;
    for (const auto& [k, v] : r_.controller.options) opts[k] = v;
    spec["options"] = std::move(opts);
    spec["poles_rad_s"] = arr(r_.controller.poles_rad_s);
    out["design"] = std::move(spec);
    if (delay_ > 0) {
      text_ += "command delay z^-" + std::to_string(delay_) + " (" + brief(delay_ * period_s_) +
               " s) between the controller and the plant\n";
    }
    out["plant"] = r_.plant;
    out["plant_model"] = {{"torque_sensor_lag", model_.torque_sensor_lag},
                          {"accelerometer_lag", model_.accelerometer_lag},
                          {"current_bandwidth_rad_s", model_.current_bandwidth_rad_s > 0.0
                                                          ? num(model_.current_bandwidth_rad_s)
                                                          : boost::json::value(nullptr)},
                          {"Ds_Nms_rad", model_.Ds_Nms_rad},
                          {"De_Nms_rad", r_.plant == "sim" ? sim_De_Nms_rad_ : 0.0},
                          {"Kt_Nm_A", plant_.Kt_Nm_A},
                          {"Jm_kgm2", plant_.Jm_kgm2},
                          {"Dm_Nms_rad", plant_.Dm_Nms_rad},
                          {"Jl_kgm2", plant_.Jl_kgm2},
                          {"Ks_Nm_rad", plant_.Ks_Nm_rad},
                          {"Rg", plant_.Rg}};
    if (r_.plant == "sim") {
      text_ += "plant: the simulated rig's (profile [sim]): J_l + J_d = " + brief(plant_.Jl_kgm2) +
               " kg m^2, D_s = " + brief(model_.Ds_Nms_rad) +
               " N m s/rad, D_e = " + brief(sim_De_Nms_rad_) + " N m s/rad\n";
    }
    if (r_.what == "bode") bode(out);
    if (r_.what == "margins") margins_of(out);
    if (r_.what == "poles") poles(out);
    if (r_.what == "drivability") drivability(out);
    if (r_.what == "robustness") robustness(out);
    if (r_.what == "ke-boundary") boundary(out);
    if (r_.what == "response") responses(out);
    return out;
  }

  std::vector<double> ratios(std::vector<double> fallback) const {
    if (r_.free_load) return {0.0};
    if (r_.ke_ratios.empty()) return fallback;
    return r_.ke_ratios;
  }

  static const char* verdict(const PoleReport& p) {
    return p.stable ? "stable" : p.marginal ? "marginal" : "unstable";
  }

  Diagram loop_at(double ke_ratio) const {
    if (r_.plant == "sim") {
      // Designed for the nominal plant, closed around the simulated one (as the sim runs it).
      const Controller c = make_controller(r_.controller, profile_.plant, profile_.period_s);
      PlantModelOptions m = model_;
      m.De_Nms_rad = ke_ratio > 0.0 ? sim_De_Nms_rad_ : 0.0;  // a free load has no environment
      return joint_loop(c.diagram(), plant_, ke_ratio * nominal_ke(r_.controller, profile_.plant),
                        m, delay_);
    }
    JointLoopOptions o;
    o.ke_ratio = ke_ratio;
    o.model = model_;
    o.delay_periods = delay_;
    return joint_loop(r_.controller, profile_.plant, profile_.period_s, o);
  }

  // plant "sim": the linear part of the profile's simulated rig (AnalysisRequest::plant).
  void take_sim_plant() {
    const std::pair<const char*, bool> given[] = {
        {"sensor_lags", r_.sensor_lags},
        {"torque_sensor_lag", r_.torque_sensor_lag},
        {"accelerometer_lag", r_.accelerometer_lag},
        {"current_bandwidth_rad_s", r_.current_bandwidth_rad_s.has_value()}};
    for (const auto& [field, set] : given) {
      if (set) {
        throw AnalysisError(field,
                            "is the simulated rig's own with {plant} \"sim\" (the profile's "
                            "[sim]): leave it out");
      }
    }
    const SimConfig s = profile_.sim.effective();
    plant_.Kt_Nm_A = s.plant.Kt_Nm_A;
    plant_.Jm_kgm2 = s.plant.Jm_kgm2;
    plant_.Dm_Nms_rad = s.plant.Dm_Nms_rad;
    plant_.Jl_kgm2 = s.load_inertia_kgm2();
    plant_.Ks_Nm_rad = s.plant.Ks_Nm_rad;
    plant_.Rg = s.plant.Rg;
    model_.Ds_Nms_rad = s.Ds_Nms_rad;
    sim_De_Nms_rad_ = s.environment.De_Nms_rad;
    model_.current_bandwidth_rad_s = s.current_bandwidth_rad_s;
    model_.torque_sensor_lag = s.sensors.torque_bandwidth_rad_s > 0.0;
    if (model_.torque_sensor_lag) plant_.g_trq_rad_s = s.sensors.torque_bandwidth_rad_s;
    model_.accelerometer_lag = s.sensors.accelerometer_bandwidth_rad_s > 0.0;
    if (model_.accelerometer_lag) plant_.g_acc_rad_s = s.sensors.accelerometer_bandwidth_rad_s;
  }

  // The cut signal: the request's, else the controller's "loop_feedback", else the plant input.
  std::string cut_signal(const Diagram& loop) const {
    if (r_.cut) return *r_.cut;
    for (const auto& n : loop.nodes()) {
      for (const auto& s : n.outputs) {
        if (s == kLoopFeedback) return s;
      }
    }
    return "iq_ref_A";
  }

  StateSpace open_loop_at(double ke_ratio, std::string& cut) const {
    const Diagram loop = loop_at(ke_ratio);
    cut = cut_signal(loop);
    try {
      return open_loop(loop, cut, period_s_);
    } catch (const std::invalid_argument& e) {
      throw AnalysisError("cut", e.what());
    }
  }

  void curve(boost::json::object& o, const std::vector<std::complex<double>>& h,
             const std::string& label) {
    const auto mag = magnitude_db(h);
    const auto ph = unwrapped_phase_deg(h);
    o["omega_rad_s"] = arr(grid_);
    o["magnitude_dB"] = arr(mag);
    o["phase_deg"] = arr(ph);
    for (std::size_t i = 0; with_csv_ && i < grid_.size(); ++i) {
      csv_ += label + "," + exact(grid_[i]) + "," + exact(mag[i]) + "," + exact(ph[i]) + "\n";
    }
  }

  // The grid-independent peak of a function (margins.hpp: peak_gain), flagged at the band edge.
  void peak(boost::json::object& o, const StateSpace& sys, std::string& text) const {
    const Peak p = peak_gain(sys, grid_);
    o["peak_dB"] = num(to_db(p.magnitude));
    o["peak_omega_rad_s"] = p.omega_rad_s;
    o["peak_at_grid_edge"] = p.at_edge;
    text += "peak " + brief(to_db(p.magnitude)) + " dB at " + brief(p.omega_rad_s) + " rad/s" +
            (p.at_edge ? " (at the grid's edge: it may be higher outside the band)" : "");
  }

  void bode(boost::json::object& out) {
    csv_ = "ke_ratio,omega_rad_s,magnitude_dB,phase_deg\n";
    boost::json::array curves;
    std::string cut;
    for (const double r : ratios({1.0})) {
      const StateSpace l = open_loop_at(r, cut);
      boost::json::object c{{"ke_ratio", r}, {"order", l.states()}};
      curve(c, FrequencyResponse(l).siso(grid_), exact(r));
      curves.push_back(std::move(c));
      text_ += "open loop at " + cut + ", K_e = " + brief(r) +
               " K_en: " + std::to_string(l.states()) + " states, " + std::to_string(grid_.size()) +
               " points (use --json or --csv for the curve)\n";
    }
    out["cut"] = cut;
    out["curves"] = std::move(curves);
  }

  // "w rad/s: margin unit [headline, smallest]" for each crossover.
  static std::string crossover_list(const std::vector<Crossover>& cs,
                                    const std::optional<Crossover>& headline,
                                    const std::optional<Crossover>& smallest, const char* unit) {
    if (cs.empty()) return " none\n";
    std::string t;
    for (const auto& c : cs) {
      std::string tags;
      if (headline && c.omega_rad_s == headline->omega_rad_s) tags = "headline";
      if (smallest && c.omega_rad_s == smallest->omega_rad_s) {
        tags += tags.empty() ? "smallest" : ", smallest";
      }
      t += "\n    " + brief(c.omega_rad_s) + " rad/s: " + brief(c.margin) + " " + unit +
           (tags.empty() ? "" : " [" + tags + "]");
    }
    return t + "\n";
  }

  void margins_of(boost::json::object& out) {
    boost::json::array results;
    std::string cut;
    for (const double r : ratios({1.0})) {
      const StateSpace l = open_loop_at(r, cut);
      const LoopMargins m = margins(l, grid_);
      const PoleReport poles = pole_report(loop_at(r).linear_model(period_s_));
      const bool stable = poles.stable;
      boost::json::array pc, gc;
      for (const auto& c : m.phase_crossovers) {
        pc.push_back({{"omega_rad_s", c.omega_rad_s}, {"gain_margin_dB", num(c.margin)}});
      }
      for (const auto& c : m.gain_crossovers) {
        gc.push_back({{"omega_rad_s", c.omega_rad_s}, {"phase_margin_deg", c.margin}});
      }
      boost::json::object o{{"ke_ratio", r},
                            {"closed_loop_stable", stable},
                            {"closed_loop", verdict(poles)},
                            {"phase_crossovers", std::move(pc)},
                            {"gain_crossovers", std::move(gc)}};
      o["gain_margin_dB"] = m.gain_margin ? num(m.gain_margin->margin) : nullptr;
      o["gain_margin_omega_rad_s"] = m.gain_margin ? num(m.gain_margin->omega_rad_s) : nullptr;
      o["phase_margin_deg"] = m.phase_margin ? num(m.phase_margin->margin) : nullptr;
      o["phase_margin_omega_rad_s"] = m.phase_margin ? num(m.phase_margin->omega_rad_s) : nullptr;
      o["smallest_gain_margin_dB"] =
          m.smallest_gain_margin ? num(m.smallest_gain_margin->margin) : nullptr;
      o["smallest_phase_margin_deg"] =
          m.smallest_phase_margin ? num(m.smallest_phase_margin->margin) : nullptr;
      results.push_back(std::move(o));
      text_ += "K_e = " + brief(r) + " K_en: GM = " +
               (m.gain_margin ? brief(m.gain_margin->margin) + " dB at " +
                                    brief(m.gain_margin->omega_rad_s) + " rad/s"
                              : std::string("none")) +
               ", PM = " +
               (m.phase_margin ? brief(m.phase_margin->margin) + " deg at " +
                                     brief(m.phase_margin->omega_rad_s) + " rad/s"
                               : std::string("none")) +
               " (headline: the lowest-frequency crossovers), closed loop " + verdict(poles) +
               "\n  phase crossovers (GM):" +
               crossover_list(m.phase_crossovers, m.gain_margin, m.smallest_gain_margin, "dB") +
               "  gain crossovers (PM):" +
               crossover_list(m.gain_crossovers, m.phase_margin, m.smallest_phase_margin, "deg");
    }
    out["cut"] = cut;
    out["headline"] =
        "gain_margin_dB and phase_margin_deg are at the lowest-frequency crossover (the "
        "dissertation's tables); smallest_* are the crossovers with the smallest |margin|";
    out["results"] = std::move(results);
  }

  void poles(boost::json::object& out) {
    boost::json::array results;
    for (const double r : ratios({1.0})) {
      const PoleReport p = pole_report(loop_at(r).linear_model(period_s_));
      boost::json::array list;
      for (const auto& z : p.poles) list.push_back({{"re", z.real()}, {"im", z.imag()}});
      results.push_back({{"ke_ratio", r},
                         {"stable", p.stable},
                         {"marginal", p.marginal},
                         {"closed_loop", verdict(p)},
                         {r_.discrete ? "max_abs_z" : "max_real_rad_s", p.worst},
                         {"poles", std::move(list)}});
      text_ += "K_e = " + brief(r) + " K_en: " + std::to_string(p.poles.size()) + " poles " +
               (r_.discrete ? "(z-plane)" : "[rad/s]") + ", " + verdict(p) + ", " +
               (r_.discrete ? "max |z| = " : "max Re s = ") + brief(p.worst) + "\n";
      for (const auto& z : p.poles) {
        text_ += "  " + brief(z.real()) + (z.imag() < 0 ? " - " : " + ") +
                 brief(std::abs(z.imag())) + "j\n";
      }
    }
    out["plane"] =
        r_.discrete ? "z (discrete at period_s; re, im dimensionless)" : "s (re, im in rad/s)";
    out["results"] = std::move(results);
  }

  void drivability(boost::json::object& out) {
    csv_ = "ke_ratio,function,omega_rad_s,magnitude_dB,phase_deg\n";
    const IdealDrivability ideal = ideal_drivability(plant_);
    const std::pair<const char*, double> ideals[] = {
        {"G_bf", ideal.G_bf}, {"G_b", ideal.G_b}, {"G_f", ideal.G_f}, {"G_fb", ideal.G_fb}};
    boost::json::object io;
    for (const auto& [name, v] : ideals) {
      io[name] = {{"value", v}, {"magnitude_dB", to_db(std::abs(v))}};
    }
    out["ideal"] = std::move(io);
    out["units"] = {{"value", "1/(kg m^2), i.e. (rad/s^2)/(N m)"},
                    {"magnitude_dB", "dB re 1/(kg m^2)"},
                    {"phase_deg", "deg"},
                    {"omega_rad_s", "rad/s"}};
    out["inputs"] =
        "tau_l^ext: external torque on the load (against positive motion), G_bf = a_l / "
        "tau_l^ext, G_b = a_m / tau_l^ext; tau_m: a motor torque injected as a disturbance at "
        "the plant's current input (tau_m / K_t, after the controller, which does not see it), "
        "G_f = a_l / tau_m, G_fb = a_m / tau_m. The controller's reference is held at zero; its "
        "command responses are --what response (POST /api/v1/analysis/response)";
    boost::json::array results;
    for (const double r : ratios({0.0})) {
      const DrivabilityMatrix m = drivability_matrix(loop_at(r), period_s_);
      const std::tuple<const char*, const StateSpace*, double> fs[] = {
          {"G_bf", &m.G_bf, ideal.G_bf},
          {"G_b", &m.G_b, ideal.G_b},
          {"G_f", &m.G_f, ideal.G_f},
          {"G_fb", &m.G_fb, ideal.G_fb}};
      boost::json::object fo;
      text_ += "K_e = " + brief(r) + " K_en:\n";
      for (const auto& [name, sys, ideal_value] : fs) {
        boost::json::object c;
        // Structurally zero: rounding noise over the whole grid (judged on the request's grid;
        // the refined one can land on a pole that the exact response cancels).
        const auto h = FrequencyResponse(*sys).siso(grid_);
        double top = 0.0;
        for (const auto& x : h) top = std::max(top, std::abs(x));
        text_ += std::string("  ") + name + ": ";
        if (top < kStructurallyZero * std::abs(ideal_value)) {
          c["structurally_zero"] = true;
          c["note"] = "max |G| on the grid is " + brief(top) +
                      " (below 1e-9 of the ideal): rounding noise of a response that is zero "
                      "by structure; no curve";
          text_ += "structurally zero (max |G| " + brief(top) + " on the grid)\n";
          fo[name] = std::move(c);
          continue;
        }
        c["structurally_zero"] = false;
        const double low = to_db(std::abs(h.front()));
        c["low_frequency_dB"] = num(low);
        text_ += brief(low) + " dB at " + brief(grid_.front()) + " rad/s, ";
        peak(c, *sys, text_);
        text_ += "\n";
        curve(c, h, exact(r) + "," + name);
        fo[name] = std::move(c);
      }
      results.push_back({{"ke_ratio", r}, {"functions", std::move(fo)}});
    }
    out["results"] = std::move(results);
  }

  void robustness(boost::json::object& out) {
    csv_ = "ke_ratio,omega_rad_s,T_dB,inv_delta_dB\n";
    std::string cut;
    const StateSpace nominal = open_loop_at(1.0, cut);
    boost::json::array results;
    for (const double r : ratios(kTableSweep)) {
      const SmallGain g = small_gain(nominal, open_loop_at(r, cut), grid_);
      results.push_back({{"ke_ratio", r},
                         {"holds", g.holds},
                         {"worst_ratio", num(g.worst_ratio)},
                         {"worst_omega_rad_s", g.worst_omega_rad_s},
                         {"worst_at_grid_edge", g.worst_at_edge},
                         {"omega_rad_s", arr(grid_)},
                         {"T_dB", arr(g.T_dB)},
                         {"inv_delta_dB", arr(g.inv_delta_dB)}});
      for (std::size_t i = 0; with_csv_ && i < grid_.size(); ++i) {
        csv_ += exact(r) + "," + exact(grid_[i]) + "," + exact(g.T_dB[i]) + "," +
                exact(g.inv_delta_dB[i]) + "\n";
      }
      text_ += "K_e = " + brief(r) + " K_en: |T| < |Delta^-1| " + (g.holds ? "holds" : "FAILS") +
               ", max |T Delta| = " + brief(g.worst_ratio) + " at " + brief(g.worst_omega_rad_s) +
               " rad/s" + (g.worst_at_edge ? " (at the band's edge)" : "") + "\n";
    }
    out["cut"] = cut;
    out["condition"] =
        "|T(jw)| < |Delta(jw)^-1| over the band, (2.61); worst_ratio is max |T Delta| over the "
        "band (grid-independent: refined at the poles and zeros and maximised between)";
    out["results"] = std::move(results);
  }

  // Around 1 (or, if unstable there, from ke_min upward), a geometric scan by factors of 2, then
  // bisection: at most log2(ke_max / ke_min) + 2 x ~20 pole reports, whatever the bounds.
  void boundary(boost::json::object& out) {
    const auto report = [&](double r) { return pole_report(loop_at(r).linear_model(period_s_)); };
    const auto stable_at = [&](double r) { return report(r).stable; };
    const KeBoundary b = ke_boundary(stable_at, r_.ke_min, r_.ke_max);
    out["closed_loop_at_nominal"] = verdict(report(1.0));
    out["closed_loop_at_free_load"] = verdict(report(0.0));
    out["stable_range_found"] = b.anchor.has_value();
    out["searched_from"] = b.anchor ? num(*b.anchor) : nullptr;
    out["upper_ke_ratio"] = b.upper ? num(*b.upper) : nullptr;
    out["lower_ke_ratio"] = b.lower ? num(*b.lower) : nullptr;
    out["searched"] = {b.min_ratio, b.max_ratio};
    const auto show = [](const std::optional<double>& x, const char* none) {
      return x ? brief(*x) + " K_en" : std::string(none);
    };
    const std::string range =
        " (searched " + brief(b.min_ratio) + " ... " + brief(b.max_ratio) + " K_en)";
    if (!b.anchor) {
      text_ += std::string(verdict(report(1.0))) +
               " at K_e = K_en, and not stable at any K_e of the scan" + range + "; " +
               verdict(report(0.0)) + " with a free load (K_e = 0)\n";
      return;
    }
    text_ += (b.nominal_stable ? std::string()
                               : std::string(verdict(report(1.0))) + " at K_e = K_en; ") +
             "stable from K_e = " + show(b.lower, "(below the search)") + " to " +
             show(b.upper, "(above the search)") + range + "\n";
  }

  // The closed-loop response from an input of the joint loop to any of its signals.
  void responses(boost::json::object& out) {
    csv_ = "ke_ratio,omega_rad_s,magnitude_dB,phase_deg\n";
    const std::string input = r_.input.value_or(kDefaultInput);
    const std::string output = r_.output.value_or(kDefaultOutput);
    boost::json::array results;
    for (const double r : ratios({1.0})) {
      StateSpace sys;
      try {
        sys = response(loop_at(r), input, output, period_s_);
      } catch (const std::invalid_argument& e) {
        const std::string m = e.what();
        throw field_error(m.rfind("input: ", 0) == 0 ? "input" : "output", e);
      }
      // G(0): s = 0, or z = 1; not finite for a pole at the origin.
      const std::complex<double> g0 =
          FrequencyResponse(sys).at_point(r_.discrete ? 1.0 : 0.0)(0, 0);
      const double dc = std::abs(g0);
      const bool dc_ok = std::isfinite(dc) && dc > 0.0;
      boost::json::object c{{"ke_ratio", r}, {"order", sys.states()}};
      c["dc_gain"] =
          std::isfinite(g0.real()) && std::isfinite(g0.imag()) ? num(g0.real()) : nullptr;
      c["dc_gain_dB"] = dc_ok ? num(to_db(dc)) : nullptr;
      const std::optional<double> bw =
          dc_ok ? first_fall_below(sys, grid_, dc / std::sqrt(2.0)) : std::nullopt;
      c["bandwidth_rad_s"] = bw ? num(*bw) : nullptr;
      // One line of the text report, once per curve (GCC 12 warns falsely on the optional when
      // this is split into appends).
      // NOLINTNEXTLINE(performance-inefficient-string-concatenation)
      text_ += input + " -> " + output + ", K_e = " + brief(r) + " K_en: DC gain " +
               (dc_ok ? brief(g0.real()) + " (" + brief(to_db(dc)) + " dB)" : "none") +
               ", -3 dB bandwidth " +
               (bw ? brief(*bw) + " rad/s" : std::string("none in the band")) + ", ";
      peak(c, sys, text_);
      text_ += "\n";
      curve(c, FrequencyResponse(sys).siso(grid_), exact(r));
      results.push_back(std::move(c));
    }
    out["input"] = input;
    out["output"] = output;
    out["bandwidth"] =
        "the lowest frequency at which |G| falls 3 dB below |G(0)| (null: no finite nonzero "
        "G(0), or no such frequency in the band)";
    out["results"] = std::move(results);
  }

  AnalysisRequest r_;  // a copy: the controller takes the profile's [design] defaults
  const RigProfile& profile_;
  bool with_csv_;
  double period_s_ = 0.0;
  int delay_ = 0;
  double w_max_ = 0.0;
  std::vector<double> grid_;
  PlantModelOptions model_;
  PlantParams plant_;            // the loop's plant: the nominal one, or the sim's (plant "sim")
  double sim_De_Nms_rad_ = 0.0;  // plant "sim": the environment's damping D_e
  std::string text_;
  std::string csv_;
};

}  // namespace

const std::vector<std::string>& analysis_kinds() {
  static const std::vector<std::string> kinds = {
      "bode", "margins", "poles", "drivability", "robustness", "ke-boundary", "response"};
  return kinds;
}

AnalysisError::AnalysisError(const std::string& field, const std::string& problem)
    : AnalysisError(field, problem,
                    field + ": " + render(problem, [](const std::string& f) { return f; })) {}

std::string AnalysisError::render(const std::string& text,
                                  const std::function<std::string(const std::string&)>& name) {
  std::string out;
  std::size_t at = 0;
  while (true) {
    const std::size_t open = text.find('{', at);
    const std::size_t close = open == std::string::npos ? open : text.find('}', open);
    if (close == std::string::npos) break;
    out += text.substr(at, open - at) + name(text.substr(open + 1, close - open - 1));
    at = close + 1;
  }
  return out + text.substr(at);
}

AnalysisError::AnalysisError(std::string field, std::string problem, const std::string& what)
    : FieldError(std::move(field), what), problem_(std::move(problem)) {}

AnalysisError AnalysisError::of_design(const std::invalid_argument& e) {
  return {design_field(e), {}, e.what()};
}

AnalysisRequest analysis_request(const std::string& what, const boost::json::object& body) {
  AnalysisRequest r;
  r.what = what;
  const auto number = [](const boost::json::value& v, const std::string& field) {
    if (!v.is_number()) throw AnalysisError(field, "must be a number");
    return v.to_number<double>();
  };
  const auto numbers = [&](const boost::json::value& v, const std::string& field) {
    if (!v.is_array()) throw AnalysisError(field, "must be an array of numbers");
    std::vector<double> out;
    for (const auto& x : v.as_array()) out.push_back(number(x, field));
    return out;
  };
  const auto flag = [](const boost::json::value& v, const std::string& field) {
    if (!v.is_bool()) throw AnalysisError(field, "must be true or false");
    return v.as_bool();
  };
  const auto text = [](const boost::json::value& v, const std::string& field) {
    if (!v.is_string()) throw AnalysisError(field, "must be a string");
    return std::string(v.as_string());
  };
  static const std::vector<std::string> known = {"profile",
                                                 "controller",
                                                 "options",
                                                 "poles_rad_s",
                                                 "ke_ratios",
                                                 "w_min_rad_s",
                                                 "w_max_rad_s",
                                                 "points",
                                                 "discrete",
                                                 "delay_periods",
                                                 "no_profile_design",
                                                 "sensor_lags",
                                                 "torque_sensor_lag",
                                                 "accelerometer_lag",
                                                 "current_bandwidth_rad_s",
                                                 "free_load",
                                                 "cut",
                                                 "input",
                                                 "output",
                                                 "ke_min",
                                                 "ke_max",
                                                 "plant"};
  for (const auto& [key, v] : body) {
    const std::string k(key);
    if (std::find(known.begin(), known.end(), k) == known.end()) {
      std::string list;
      for (const auto& n : known) list += (list.empty() ? "" : ", ") + n;
      throw AnalysisError(k, "unknown field (known: " + list + ")");
    }
    if (k == "controller") r.controller.type = text(v, k);
    if (k == "options") {
      if (!v.is_object()) throw AnalysisError(k, "must be an object of numbers");
      for (const auto& [name, x] : v.as_object()) {
        const std::string field = "options." + std::string(name);
        r.controller.options[std::string(name)] = number(x, field);
      }
    }
    if (k == "poles_rad_s") r.controller.poles_rad_s = numbers(v, k);
    if (k == "ke_ratios") {
      r.ke_ratios = numbers(v, k);
      if (r.ke_ratios.empty()) throw AnalysisError(k, "must not be empty (leave it out)");
    }
    if (k == "w_min_rad_s") r.w_min_rad_s = number(v, k);
    if (k == "w_max_rad_s") r.w_max_rad_s = number(v, k);
    if (k == "points") {
      const double p = number(v, k);
      if (!std::isfinite(p) || p != std::floor(p)) throw AnalysisError(k, "must be an integer");
      r.points = p > 1e9 ? 1000000000 : p < -1e9 ? -1000000000 : static_cast<int>(p);
    }
    if (k == "discrete") r.discrete = flag(v, k);
    if (k == "no_profile_design") r.no_profile_design = flag(v, k);
    if (k == "delay_periods") {
      const double n = number(v, k);
      if (!std::isfinite(n) || n != std::floor(n)) throw AnalysisError(k, "must be an integer");
      r.delay_periods = n > 1e6 ? 1000000 : n < -1e6 ? -1000000 : static_cast<int>(n);
    }
    if (k == "sensor_lags") r.sensor_lags = flag(v, k);
    if (k == "torque_sensor_lag") r.torque_sensor_lag = flag(v, k);
    if (k == "accelerometer_lag") r.accelerometer_lag = flag(v, k);
    if (k == "current_bandwidth_rad_s") r.current_bandwidth_rad_s = number(v, k);
    if (k == "input") r.input = text(v, k);
    if (k == "output") r.output = text(v, k);
    if (k == "free_load") r.free_load = flag(v, k);
    if (k == "cut") r.cut = text(v, k);
    if (k == "ke_min") r.ke_min = number(v, k);
    if (k == "ke_max") r.ke_max = number(v, k);
    if (k == "plant") r.plant = text(v, k);
  }
  if (!body.contains("controller")) throw AnalysisError("controller", "is required");
  return r;
}

AnalysisResult analyze(const AnalysisRequest& request, const RigProfile& profile,
                       const AnalysisLimits& limits, AnalysisCsv csv) {
  return Analysis(request, profile, limits, csv).run();
}

}  // namespace jointrig
