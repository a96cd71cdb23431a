// jointrig analyze --profile P --controller C --what bode|margins|poles|drivability|robustness|
//                  ke-boundary|response [--ke-ratio R ...] [--w-min W --w-max W --points N]
//                  [--discrete [--delay-periods N]] [--no-profile-design] [--free-load] [--cut
//                  SIGNAL] [--input IN --output SIGNAL]
//                  [--sensor-lags | --torque-sensor-lag --accelerometer-lag]
//                  [--current-bandwidth W] [--ke-min R --ke-max R] [--csv]
//                  [--poles ..] [--ken K] [--option key=value]... [--plant nominal|sim]
// Linear analysis of one controller, designed for the profile's nominal parameters, closed
// around the linear plant (the nominal one, or the simulated rig's with --plant sim) with K_e =
// ratio * K_en (daemon/plan/analysis_document.hpp, shared with
// POST /api/v1/analysis/{kind}). Curves go out as JSON arrays, or as CSV with --csv.

#include <algorithm>
#include <iostream>
#include <map>

#include "daemon/cli/cli.hpp"
#include "daemon/cli/cli_spec.hpp"
#include "daemon/plan/analysis_document.hpp"
#include "rigs/profile/profile.hpp"

namespace jointrig::cli {

namespace {

struct AnalyzeArgs {
  SpecArgs spec;
  AnalysisRequest request;
  bool csv = false;
  // Options whose absence is the request's default (an empty std::optional), read after parsing.
  double w_max_rad_s = 0.0;
  double current_bandwidth_rad_s = 0.0;
  int delay_periods = 0;
  std::string cut, input, output;
  CLI::Option* delay_opt = nullptr;
  CLI::Option* w_max_opt = nullptr;
  CLI::Option* current_bandwidth_opt = nullptr;
  CLI::Option* cut_opt = nullptr;
  CLI::Option* input_opt = nullptr;
  CLI::Option* output_opt = nullptr;
};

// The option of each request field, for messages.
std::string option_of(const std::string& field) {
  static const std::map<std::string, std::string> options = {
      {"what", "--what"},
      {"ke_ratios", "--ke-ratio"},
      {"free_load", "--free-load"},
      {"w_min_rad_s", "--w-min"},
      {"w_max_rad_s", "--w-max"},
      {"points", "--points"},
      {"ke_min", "--ke-min"},
      {"ke_max", "--ke-max"},
      {"cut", "--cut"},
      {"controller", "--controller"},
      {"discrete", "--discrete"},
      {"delay_periods", "--delay-periods"},
      {"no_profile_design", "--no-profile-design"},
      {"input", "--input"},
      {"output", "--output"},
      {"current_bandwidth_rad_s", "--current-bandwidth"},
      {"plant", "--plant"},
      {"sensor_lags", "--sensor-lags"},
      {"torque_sensor_lag", "--torque-sensor-lag"},
      {"accelerometer_lag", "--accelerometer-lag"}};
  const auto it = options.find(field);
  return it == options.end() ? field : it->second;
}

int analyze_verb(AnalyzeArgs& a, const Common& common) {
  const RigProfile profile = load_profile(a.spec.profile);
  a.request.controller = spec_from(a.spec);
  if (a.w_max_opt->count() > 0) a.request.w_max_rad_s = a.w_max_rad_s;
  if (a.current_bandwidth_opt->count() > 0) {
    a.request.current_bandwidth_rad_s = a.current_bandwidth_rad_s;
  }
  if (a.delay_opt->count() > 0) a.request.delay_periods = a.delay_periods;
  if (a.cut_opt->count() > 0) a.request.cut = a.cut;
  if (a.input_opt->count() > 0) a.request.input = a.input;
  if (a.output_opt->count() > 0) a.request.output = a.output;
  const auto& kinds = analysis_kinds();
  const bool known = std::find(kinds.begin(), kinds.end(), a.request.what) != kinds.end();
  const std::string& what = a.request.what;
  if (a.csv && known && what != "bode" && what != "drivability" && what != "robustness" &&
      what != "response") {
    throw BadInput("--csv", "only bode, drivability, robustness and response have curves");
  }
  AnalysisResult result;
  try {
    result = analyze(a.request, profile, {}, a.csv ? AnalysisCsv::yes : AnalysisCsv::no);
  } catch (const AnalysisError& e) {
    if (e.problem().empty()) {
      // The design's own error: the controller's, with its own field, as `jointrig design`
      // reports it (rebuilding it throws that error again).
      (void)make_controller(a.request.no_profile_design
                                ? a.request.controller
                                : profile_design(profile, a.request.controller),
                            profile.plant, profile.period_s);
      throw;
    }
    throw BadInput(option_of(e.field()), AnalysisError::render(e.problem(), option_of));
  }
  if (a.csv) {
    std::cout << result.csv;
  } else if (common.json) {
    print_json(result.document);
  } else {
    std::cout << result.text;
  }
  return kExitOk;
}

}  // namespace

Verb add_analyze(CLI::App& app, const Common& common) {
  auto args = std::make_shared<AnalyzeArgs>();
  AnalysisRequest& r = args->request;
  auto* cmd = app.add_subcommand("analyze", "Linear analysis of a controller on a rig profile");
  add_spec_options(*cmd, args->spec);
  cmd->add_option("--what", r.what,
                  "bode | margins | poles | drivability | robustness | ke-boundary | response")
      ->required();
  cmd->add_option("--ke-ratio", r.ke_ratios,
                  "K_e / K_en of the plant (several allowed; default 1, drivability: free load, "
                  "robustness: 0.5 1 2 3 4 5 5.5)");
  cmd->add_option("--w-min", r.w_min_rad_s, "Lowest frequency [rad/s]")->capture_default_str();
  args->w_max_opt =
      cmd->add_option("--w-max", args->w_max_rad_s,
                      "Highest frequency [rad/s] (default 1e5, or Nyquist with --discrete)");
  cmd->add_option("--points", r.points, "Number of log-spaced frequencies")->capture_default_str();
  cmd->add_flag("--discrete", r.discrete, "Analyse the ZOH-discretised loop at the period");
  args->delay_opt = cmd->add_option(
      "--delay-periods", args->delay_periods,
      "With --discrete: the rig's command delay z^-N [periods] (default: the profile's [rig] "
      "delay_periods)");
  cmd->add_flag("--no-profile-design", r.no_profile_design,
                "Design with the controller's own defaults, not the profile's [design] options");
  cmd->add_flag("--csv", args->csv, "Print the curves as CSV");
  cmd->add_flag("--sensor-lags", r.sensor_lags,
                "Both sensor lags (--torque-sensor-lag and --accelerometer-lag)");
  cmd->add_flag("--torque-sensor-lag", r.torque_sensor_lag,
                "Measure tau_s through the first-order lag g_trq / (s + g_trq) of the profile");
  cmd->add_flag("--accelerometer-lag", r.accelerometer_lag,
                "Measure a_l through the first-order lag g_acc / (s + g_acc) of the profile");
  args->current_bandwidth_opt = cmd->add_option(
      "--current-bandwidth", args->current_bandwidth_rad_s,
      "First-order current loop i_q = w / (s + w) i_q^ref [rad/s] (default: ideal, i_q = "
      "i_q^ref)");
  cmd->add_flag("--free-load", r.free_load, "No environment (K_e = 0) instead of --ke-ratio");
  cmd->add_option("--plant", r.plant,
                  "The plant to close the loop around: nominal (the profile's [plant]) or sim "
                  "(the simulated rig's linear part from [sim]: K_t, J_m, D_m, J_l + J_d, K_s, "
                  "R_g, D_s, D_e, its current loop and sensor lags); designed for nominal either "
                  "way")
      ->capture_default_str();
  args->cut_opt = cmd->add_option(
      "--cut", args->cut, "Signal to open the loop at (default ctrl.loop_feedback, else iq_ref_A)");
  args->input_opt = cmd->add_option(
      "--input", args->input,
      "response: input of the joint loop, ref (the controller's reference, default), "
      "tau_ext_in_Nm (external torque on the load) or tau_m_Nm (motor torque disturbance)");
  args->output_opt = cmd->add_option(
      "--output", args->output,
      "response: any signal of the loop, plant.<plant output> (e.g. plant.tau_s_true_Nm, the "
      "default, plant.a_l_true_rad_s2, plant.theta_l_rad) or ctrl.<controller signal>");
  cmd->add_option("--ke-min", r.ke_min, "ke-boundary: lowest K_e / K_en searched")
      ->capture_default_str();
  cmd->add_option("--ke-max", r.ke_max, "ke-boundary: highest K_e / K_en searched")
      ->capture_default_str();
  return [args, &common]() { return analyze_verb(*args, common); };
}

}  // namespace jointrig::cli
