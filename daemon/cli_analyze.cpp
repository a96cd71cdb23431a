// jointrig analyze --profile P --controller C --what bode|margins|poles|drivability|robustness|
//                  ke-boundary [--ke-ratio R ...] [--w-min W --w-max W --points N] [--discrete]
//                  [--free-load] [--cut SIGNAL] [--sensor-lags] [--ke-min R --ke-max R] [--csv]
//                  [--poles ..] [--ken K] [--option key=value]...
// Linear analysis of one controller, designed for the profile's nominal parameters, closed
// around the linear plant with K_e = ratio * K_en (rt_core/analysis). Curves go out as JSON
// arrays, or as CSV with --csv.

#include <cmath>
#include <iostream>
#include <numbers>

#include "daemon/cli.hpp"
#include "daemon/cli_spec.hpp"
#include "rigs/profile.hpp"
#include "rt_core/analysis/drivability.hpp"
#include "rt_core/analysis/frequency_response.hpp"
#include "rt_core/analysis/joint_loop.hpp"
#include "rt_core/analysis/loop_cut.hpp"
#include "rt_core/analysis/margins.hpp"
#include "rt_core/analysis/robustness.hpp"
#include "rt_core/analysis/stability.hpp"

namespace jointrig::cli {

namespace {

using namespace jointrig::analysis;

const std::vector<std::string> kWhat = {"bode",        "margins",    "poles",
                                        "drivability", "robustness", "ke-boundary"};
// The K_e sweep of Tables 2.1 and 4.2, the default of --what robustness.
const std::vector<double> kTableSweep = {0.5, 1.0, 2.0, 3.0, 4.0, 5.0, 5.5};

struct AnalyzeArgs {
  SpecArgs spec;
  std::string what;
  std::vector<double> ke_ratios;
  double w_min = 1.0;
  double w_max = 0.0;  // 0: 1e5 rad/s, or the Nyquist frequency with --discrete
  int points = 1000;
  bool discrete = false;
  bool csv = false;
  bool sensor_lags = false;
  bool free_load = false;
  std::string cut;
  double ke_min = 1e-4;
  double ke_max = 1e4;
};

// JSON has no infinity or NaN.
boost::json::value num(double x) {
  return std::isfinite(x) ? boost::json::value(x) : boost::json::value(nullptr);
}

boost::json::array arr(const std::vector<double>& v) {
  boost::json::array a;
  for (const double x : v) a.push_back(num(x));
  return a;
}

class Analysis {
 public:
  explicit Analysis(const AnalyzeArgs& a)
      : args_(a), profile_(load_profile(a.spec.profile)), spec_(spec_from(a.spec)) {
    if (std::find(kWhat.begin(), kWhat.end(), a.what) == kWhat.end()) {
      std::string known;
      for (const auto& k : kWhat) known += (known.empty() ? "" : ", ") + k;
      throw BadInput("--what: unknown analysis '" + a.what + "' (known: " + known + ")");
    }
    for (const double r : a.ke_ratios) {
      if (!std::isfinite(r) || r <= 0.0) {
        throw BadInput("--ke-ratio: must be positive and finite (got " + std::to_string(r) + ")");
      }
    }
    if (a.free_load && !a.ke_ratios.empty()) {
      throw BadInput("--free-load: conflicts with --ke-ratio");
    }
    if (a.free_load && a.what == "ke-boundary") {
      throw BadInput("--free-load: ke-boundary searches K_e itself");
    }
    if (!std::isfinite(a.w_min) || a.w_min <= 0.0) {
      throw BadInput("--w-min: must be positive and finite");
    }
    period_s_ = a.discrete ? profile_.period_s : 0.0;
    const double nyquist = std::numbers::pi / profile_.period_s;
    w_max_ = a.w_max != 0.0 ? a.w_max : (a.discrete ? nyquist : 1e5);
    if (!std::isfinite(w_max_) || w_max_ <= a.w_min) {
      throw BadInput("--w-max: must be finite and greater than --w-min (empty or inverted range)");
    }
    if (a.discrete && w_max_ > nyquist * (1.0 + 1e-12)) {
      throw BadInput("--w-max: exceeds the Nyquist frequency " + std::to_string(nyquist) +
                     " rad/s of the profile's period with --discrete");
    }
    if (a.points < 2) throw BadInput("--points: must be at least 2");
    if (a.csv && a.what != "bode" && a.what != "drivability" && a.what != "robustness") {
      throw BadInput("--csv: only bode, drivability and robustness have curves");
    }
    if (!(a.ke_min > 0.0 && a.ke_min < 1.0)) throw BadInput("--ke-min: must be in (0, 1)");
    if (!(a.ke_max > 1.0) || !std::isfinite(a.ke_max)) {
      throw BadInput("--ke-max: must be finite and greater than 1");
    }
    grid_ = logspace(a.w_min, w_max_, a.points);
    model_.torque_sensor_lag = a.sensor_lags;
    model_.accelerometer_lag = a.sensor_lags;
  }

  int run(const Common& common) {
    boost::json::object out{
        {"what", args_.what},       {"controller", spec_.type},
        {"profile", profile_.name}, {"discrete", args_.discrete},
        {"period_s", period_s_},    {"Ken_Nm_rad", nominal_ke(spec_, profile_.plant)}};
    if (args_.what == "bode") bode(out);
    if (args_.what == "margins") margins_of(out);
    if (args_.what == "poles") poles(out);
    if (args_.what == "drivability") drivability(out);
    if (args_.what == "robustness") robustness(out);
    if (args_.what == "ke-boundary") boundary(out);
    if (args_.csv) {
      std::cout << csv_;
    } else if (common.json) {
      print_json(out);
    } else {
      std::cout << text_;
    }
    return kExitOk;
  }

 private:
  std::vector<double> ratios(std::vector<double> fallback) const {
    if (args_.free_load) return {0.0};
    return args_.ke_ratios.empty() ? fallback : args_.ke_ratios;
  }

  static const char* verdict(const PoleReport& p) {
    return p.stable ? "stable" : p.marginal ? "marginal" : "unstable";
  }

  Diagram loop_at(double ke_ratio) const {
    JointLoopOptions o;
    o.ke_ratio = ke_ratio;
    o.model = model_;
    return joint_loop(spec_, profile_.plant, profile_.period_s, o);
  }

  // The cut signal: --cut, else the controller's "loop_feedback", else the plant input.
  std::string cut_signal(const Diagram& loop) const {
    if (!args_.cut.empty()) return args_.cut;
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
      throw BadInput(std::string("--cut: ") + e.what());
    }
  }

  void curve(boost::json::object& o, const std::vector<std::complex<double>>& h,
             const std::string& label) {
    const auto mag = magnitude_db(h);
    const auto ph = unwrapped_phase_deg(h);
    o["omega_rad_s"] = arr(grid_);
    o["magnitude_dB"] = arr(mag);
    o["phase_deg"] = arr(ph);
    for (std::size_t i = 0; i < grid_.size(); ++i) {
      csv_ += label + "," + std::to_string(grid_[i]) + "," + std::to_string(mag[i]) + "," +
              std::to_string(ph[i]) + "\n";
    }
  }

  void bode(boost::json::object& out) {
    csv_ = "ke_ratio,omega_rad_s,magnitude_dB,phase_deg\n";
    boost::json::array curves;
    std::string cut;
    for (const double r : ratios({1.0})) {
      const StateSpace l = open_loop_at(r, cut);
      boost::json::object c{{"ke_ratio", r}, {"order", l.states()}};
      curve(c, FrequencyResponse(l).siso(grid_), std::to_string(r));
      curves.push_back(std::move(c));
      text_ += "open loop at " + cut + ", K_e = " + std::to_string(r) +
               " K_en: " + std::to_string(l.states()) + " states, " + std::to_string(grid_.size()) +
               " points (use --json or --csv for the curve)\n";
    }
    out["cut"] = cut;
    out["curves"] = std::move(curves);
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
      text_ += "K_e = " + std::to_string(r) + " K_en: GM = " +
               (m.gain_margin ? std::to_string(m.gain_margin->margin) + " dB at " +
                                    std::to_string(m.gain_margin->omega_rad_s) + " rad/s"
                              : std::string("none")) +
               ", PM = " +
               (m.phase_margin ? std::to_string(m.phase_margin->margin) + " deg at " +
                                     std::to_string(m.phase_margin->omega_rad_s) + " rad/s"
                               : std::string("none")) +
               " (lowest-frequency crossovers; " + std::to_string(m.phase_crossovers.size()) +
               " phase and " + std::to_string(m.gain_crossovers.size()) +
               " gain crossovers, smallest GM " +
               (m.smallest_gain_margin ? std::to_string(m.smallest_gain_margin->margin) : "-") +
               " dB, smallest PM " +
               (m.smallest_phase_margin ? std::to_string(m.smallest_phase_margin->margin) : "-") +
               " deg), closed loop " + verdict(poles) + "\n";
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
                         {args_.discrete ? "max_abs_z" : "max_real_rad_s", p.worst},
                         {"poles", std::move(list)}});
      text_ += "K_e = " + std::to_string(r) + " K_en: " + std::to_string(p.poles.size()) +
               " poles, " + verdict(p) + ", " + (args_.discrete ? "max |z| = " : "max Re s = ") +
               std::to_string(p.worst) + "\n";
      for (const auto& z : p.poles) {
        text_ += "  " + std::to_string(z.real()) + (z.imag() < 0 ? " - " : " + ") +
                 std::to_string(std::abs(z.imag())) + "j\n";
      }
    }
    out["results"] = std::move(results);
  }

  void drivability(boost::json::object& out) {
    csv_ = "ke_ratio,function,omega_rad_s,magnitude_dB,phase_deg\n";
    const IdealDrivability ideal = ideal_drivability(profile_.plant);
    const std::pair<const char*, double> ideals[] = {
        {"G_bf", ideal.G_bf}, {"G_b", ideal.G_b}, {"G_f", ideal.G_f}, {"G_fb", ideal.G_fb}};
    boost::json::object io;
    for (const auto& [name, v] : ideals) {
      io[name] = {{"value", v}, {"magnitude_dB", 20.0 * std::log10(std::abs(v))}};
    }
    out["ideal"] = std::move(io);
    out["inputs"] =
        "tau_l^ext: external torque on the load (against positive motion); tau_m: motor torque "
        "added at the plant's current input as tau_m / K_t, unseen by the controller";
    boost::json::array results;
    for (const double r : ratios({0.0})) {
      const DrivabilityMatrix m = drivability_matrix(loop_at(r), period_s_);
      const std::pair<const char*, const StateSpace*> fs[] = {
          {"G_bf", &m.G_bf}, {"G_b", &m.G_b}, {"G_f", &m.G_f}, {"G_fb", &m.G_fb}};
      boost::json::object fo;
      text_ += "K_e = " + std::to_string(r) + " K_en:\n";
      for (const auto& [name, sys] : fs) {
        const auto h = FrequencyResponse(*sys).siso(grid_);
        boost::json::object c;
        const auto mag = magnitude_db(h);
        const auto peak = std::max_element(mag.begin(), mag.end());
        c["low_frequency_dB"] = num(mag.front());
        c["peak_dB"] = num(*peak);
        c["peak_omega_rad_s"] = grid_[static_cast<std::size_t>(peak - mag.begin())];
        curve(c, h, std::to_string(r) + "," + name);
        text_ += std::string("  ") + name + ": " + std::to_string(mag.front()) + " dB at " +
                 std::to_string(grid_.front()) + " rad/s, peak " + std::to_string(*peak) +
                 " dB at " + std::to_string(grid_[static_cast<std::size_t>(peak - mag.begin())]) +
                 " rad/s\n";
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
                         {"omega_rad_s", arr(grid_)},
                         {"T_dB", arr(g.T_dB)},
                         {"inv_delta_dB", arr(g.inv_delta_dB)}});
      for (std::size_t i = 0; i < grid_.size(); ++i) {
        csv_ += std::to_string(r) + "," + std::to_string(grid_[i]) + "," +
                std::to_string(g.T_dB[i]) + "," + std::to_string(g.inv_delta_dB[i]) + "\n";
      }
      text_ += "K_e = " + std::to_string(r) + " K_en: |T| < |Delta^-1| " +
               (g.holds ? "holds" : "FAILS") +
               ", worst |T Delta| = " + std::to_string(g.worst_ratio) + " at " +
               std::to_string(g.worst_omega_rad_s) + " rad/s\n";
    }
    out["cut"] = cut;
    out["condition"] = "|T(jw)| < |Delta(jw)^-1| over the band, (2.61)";
    out["results"] = std::move(results);
  }

  void boundary(boost::json::object& out) {
    const auto stable_at = [&](double r) {
      return pole_report(loop_at(r).linear_model(period_s_)).stable;
    };
    KeBoundary b;
    try {
      b = ke_boundary(stable_at, args_.ke_min, args_.ke_max);
    } catch (const std::invalid_argument& e) {
      throw BadInput(std::string("--controller: ") + e.what());
    }
    out["upper_ke_ratio"] = b.upper ? num(*b.upper) : nullptr;
    out["lower_ke_ratio"] = b.lower ? num(*b.lower) : nullptr;
    out["searched"] = {b.min_ratio, b.max_ratio};
    const auto show = [](const std::optional<double>& x, const char* none) {
      return x ? std::to_string(*x) + " K_en" : std::string(none);
    };
    text_ += "stable from K_e = " + show(b.lower, "(below the search)") + " to " +
             show(b.upper, "(above the search)") + " (searched " + std::to_string(b.min_ratio) +
             " ... " + std::to_string(b.max_ratio) + " K_en)\n";
  }

  const AnalyzeArgs& args_;
  RigProfile profile_;
  ControllerSpec spec_;
  double period_s_ = 0.0;
  double w_max_ = 0.0;
  std::vector<double> grid_;
  PlantModelOptions model_;
  std::string text_;
  std::string csv_;
};

}  // namespace

Verb add_analyze(CLI::App& app, const Common& common) {
  auto args = std::make_shared<AnalyzeArgs>();
  auto* cmd = app.add_subcommand("analyze", "Linear analysis of a controller on a rig profile");
  add_spec_options(*cmd, args->spec);
  cmd->add_option("--what", args->what,
                  "bode | margins | poles | drivability | robustness | ke-boundary")
      ->required();
  cmd->add_option("--ke-ratio", args->ke_ratios,
                  "K_e / K_en of the plant (several allowed; default 1, drivability: free load, "
                  "robustness: 0.5 1 2 3 4 5 5.5)");
  cmd->add_option("--w-min", args->w_min, "Lowest frequency [rad/s]")->capture_default_str();
  cmd->add_option("--w-max", args->w_max,
                  "Highest frequency [rad/s] (default 1e5, or Nyquist with --discrete)");
  cmd->add_option("--points", args->points, "Number of log-spaced frequencies")
      ->capture_default_str();
  cmd->add_flag("--discrete", args->discrete, "Analyse the ZOH-discretised loop at the period");
  cmd->add_flag("--csv", args->csv, "Print the curves as CSV");
  cmd->add_flag("--sensor-lags", args->sensor_lags,
                "Include the torque-sensor and accelerometer first-order lags");
  cmd->add_flag("--free-load", args->free_load, "No environment (K_e = 0) instead of --ke-ratio");
  cmd->add_option("--cut", args->cut,
                  "Signal to open the loop at (default ctrl.loop_feedback, else iq_ref_A)");
  cmd->add_option("--ke-min", args->ke_min, "ke-boundary: lowest K_e / K_en searched")
      ->capture_default_str();
  cmd->add_option("--ke-max", args->ke_max, "ke-boundary: highest K_e / K_en searched")
      ->capture_default_str();
  return [args, &common]() { return Analysis(*args).run(common); };
}

}  // namespace jointrig::cli
