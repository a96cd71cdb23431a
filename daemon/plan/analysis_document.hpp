#pragma once
// The one linear analysis of a controller on a rig profile, printed by `jointrig analyze` and
// returned by POST /api/v1/analysis/{bode,margins,poles,drivability,robustness,ke-boundary,
// response}:
// the request, its validation (an error names the request's field), and the JSON document, with
// the command line's text and CSV forms beside it. The controller is designed for the profile's
// nominal parameters and closed around the linear plant with K_e = ratio * K_en
// (rt_core/analysis/joint_loop.hpp).

#include <boost/json.hpp>
#include <cstddef>
#include <cstdint>
#include <functional>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include "rigs/profile/profile.hpp"
#include "rt_core/controllers/controller.hpp"
#include "rt_core/core/field_error.hpp"

namespace jointrig {

/// bode, margins, poles, drivability, robustness, ke-boundary, response.
const std::vector<std::string>& analysis_kinds();

/// Field names are those of the API's request body; the CLI's options are in brackets. An
/// optional field that is empty takes its default; a given value is always checked (0 is not
/// "unset").
struct AnalysisRequest {
  std::string what;           ///< one of analysis_kinds() (--what)
  ControllerSpec controller;  ///< type, options, poles_rad_s (--controller, --option, --poles)
  /// K_e / K_en of the plant (--ke-ratio); empty: 1, drivability: a free load (0), robustness:
  /// the sweep of Tables 2.1 and 4.2 (0.5 1 2 3 4 5 5.5). The API's [] is a bad request.
  std::vector<double> ke_ratios;
  double w_min_rad_s = 1.0;  ///< lowest frequency (--w-min)
  /// Highest frequency (--w-max); empty: 1e5, or the Nyquist frequency if discrete.
  std::optional<double> w_max_rad_s;
  int points = 1000;      ///< log-spaced frequencies (--points)
  bool discrete = false;  ///< the ZOH-discretised loop at the profile's period (--discrete)
  /// The rig's command delay z^-N on the command path, N in control periods
  /// (--delay-periods); empty: the profile's [rig] delay_periods with {discrete}, none without.
  /// N > 0 needs {discrete} (a sampled delay has no continuous-time model).
  std::optional<int> delay_periods;
  /// Design with the controller's own defaults instead of the profile's [design] options
  /// (--no-profile-design): the seed's gains on a profile that carries its own.
  bool no_profile_design = false;
  bool sensor_lags = false;  ///< both sensor lags below (--sensor-lags)
  bool torque_sensor_lag =
      false;  ///< tau_s measured through g_trq/(s + g_trq) (--torque-sensor-lag)
  bool accelerometer_lag = false;  ///< a_l measured through g_acc/(s + g_acc) (--accelerometer-lag)
  /// First-order current loop i_q = w_c / (s + w_c) i_q^ref (--current-bandwidth); empty: ideal.
  std::optional<double> current_bandwidth_rad_s;
  bool free_load = false;  ///< K_e = 0 instead of ke_ratios (--free-load)
  /// Signal to open the loop at (--cut); empty: ctrl.loop_feedback, else iq_ref_A.
  std::optional<std::string> cut;
  /// response: the loop's input (--input; empty: "ref") and any signal of the loop (--output;
  /// empty: "plant.tau_s_true_Nm"); only for response.
  std::optional<std::string> input;
  std::optional<std::string> output;
  /// The plant the loop is closed around (--plant): "nominal", the profile's [plant] (the
  /// default); or "sim", the simulated rig's linear part from the profile's [sim] (with `ideal`
  /// applied): its K_t, J_m, D_m, J_l + J_d, K_s, R_g, the torsion damping D_s, the
  /// environment's damping D_e (with K_e > 0), its current loop and its torque sensor and
  /// accelerometer lags. The controller is designed for the nominal plant either way. The sim's
  /// nonlinear parts (friction, saturation, noise, quantisation, its velocity filter) are not
  /// modelled. With "sim", the sensor lags and current_bandwidth_rad_s are the sim's: giving
  /// them is a bad request.
  std::string plant = "nominal";
  double ke_min = 1e-4;  ///< ke-boundary: lowest K_e / K_en searched (--ke-min)
  double ke_max = 1e4;   ///< ke-boundary: highest K_e / K_en searched (--ke-max)
};

/// Upper bounds for a caller that must not compute for long (the HTTP API); 0: no bound.
struct AnalysisLimits {
  int max_points = 0;
  std::size_t max_ke_ratios = 0;
};

/// A bad request. field() is the request's field: "points", "ke_ratios", "controller",
/// "options.g_dm_rad_s", "poles_rad_s", ...; what() is "<field>: <problem>", where problem()
/// names other fields as {field} (render() spells them: the API as fields, the CLI as options),
/// or, for an error of the controller's design, that error's own message (problem() empty).
class AnalysisError : public FieldError {
 public:
  AnalysisError(const std::string& field, const std::string& problem);
  /// The controller design's own error (what(), e.g. "controller.options.x must be ..."),
  /// with the request field it names.
  static AnalysisError of_design(const std::invalid_argument& e);

  [[nodiscard]] const std::string& problem() const { return problem_; }
  /// `text` with every {field} replaced by name(field).
  static std::string render(const std::string& text,
                            const std::function<std::string(const std::string&)>& name);

 private:
  AnalysisError(std::string field, std::string problem, const std::string& what);
  std::string problem_;
};

struct AnalysisResult {
  boost::json::object document;  ///< `jointrig analyze --json`, the API's response
  std::string text;              ///< the command line's summary
  std::string csv;  ///< the curves of bode, drivability, robustness and response, if asked for
};

/// The CSV of the curves costs more than the analysis (text for every point), so only the
/// command line's --csv asks for it.
enum class AnalysisCsv : std::uint8_t { no, yes };

/// The request of a JSON body (the API's): {"controller": str (required), "options": {name:
/// number}, "poles_rad_s": [number], "ke_ratios": [number], "w_min_rad_s", "w_max_rad_s":
/// number, "points": integer, "delay_periods": integer, "discrete", "no_profile_design",
/// "sensor_lags", "torque_sensor_lag",
/// "accelerometer_lag", "free_load": bool, "current_bandwidth_rad_s": number, "cut", "input",
/// "output": str, "ke_min", "ke_max": number, "plant": "nominal" | "sim", "profile": str (read
/// by the caller)}, what =
/// `what`. Throws
/// AnalysisError naming a missing, mistyped or unknown field; the values are checked by
/// analyze().
AnalysisRequest analysis_request(const std::string& what, const boost::json::object& body);

/// Validates `request` against `profile` and `limits`, then runs it. Throws AnalysisError before
/// computing anything for a bad request field, and for a controller that cannot be analysed
/// (a design error, an unknown cut, input or output signal). A loop unstable at K_en is a result
/// of ke-boundary, not an error.
AnalysisResult analyze(const AnalysisRequest& request, const RigProfile& profile,
                       const AnalysisLimits& limits = {}, AnalysisCsv csv = AnalysisCsv::no);

}  // namespace jointrig
