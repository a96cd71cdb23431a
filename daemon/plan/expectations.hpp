#pragma once
// Expectations on scalar metrics: a metric, its SI unit, limits (min and/or max, an optional
// marginal guard band inside them) and a measured value give PASS, MARGINAL or FAIL with the
// limit and a reason. One mechanism for the plans' `expect` (web/API.md's Expectation) and the
// acceptance battery's measurements.
//
//   fail      value missing or not finite, value < min, or value > max
//   marginal  within [min, max], but closer than `marginal` to a limit that is set (passes)
//   pass      otherwise
//
// Limits are checked once, where they are read (check_limits(): at least one of min and max,
// min <= max, marginal >= 0 and finite, a marginal band narrower than the range), so that
// evaluate() itself never fails.

#include <boost/json/object.hpp>
#include <optional>
#include <string>
#include <string_view>

namespace jointrig {

struct ExpectLimits {
  std::optional<double> min;  ///< in the metric's unit
  std::optional<double> max;  ///< in the metric's unit
  double marginal = 0.0;      ///< guard band inside the limits, in the metric's unit; 0: none
};

enum class ExpectStatus { pass, marginal, fail };
std::string_view to_string(ExpectStatus s);

struct ExpectResult {
  std::string metric;
  std::string unit;  ///< SI unit (metric_unit()); empty for a ratio or count
  ExpectLimits limits;
  std::optional<double> value;  ///< empty: not measured
  ExpectStatus status = ExpectStatus::fail;
  std::string reason;  ///< "7.3 % is above the maximum 5 %"
  [[nodiscard]] bool passed() const { return status != ExpectStatus::fail; }
};

/// The SI unit of a metric from its name's suffix: "overshoot_pct" -> "%", "settling_time_s" ->
/// "s", "peak_torsion_torque_Nm" -> "N m", "growth_rate_1_s" -> "1/s", "gbf_low_db" -> "dB",
/// and the compound suffixes "kt_Nm_A" -> "N m/A", "viscous_Nms_rad" -> "N m s/rad",
/// "ks_Nm_rad" -> "N m/rad", "jm_kgm2" -> "kg m^2" (the longest suffix the name ends with); ""
/// for a name without a unit suffix (a ratio, a count).
std::string metric_unit(std::string_view metric);

/// Checks limits read from field `field` (e.g. "expect.overshoot_pct"); throws FieldError naming
/// `field` or its member ("expect.overshoot_pct.max").
void check_limits(const ExpectLimits& limits, const std::string& field);

/// Reads {"min", "max", "marginal"} (numbers) and checks them (check_limits()). Throws
/// FieldError.
ExpectLimits limits_from_json(const boost::json::object& o, const std::string& field);

/// Evaluates `value` against checked `limits`.
ExpectResult evaluate(const std::string& metric, const ExpectLimits& limits,
                      std::optional<double> value);

/// web/API.md's Expectation; `point` is a ke_sweep point's index (null: none).
boost::json::object to_json(const ExpectResult& r, std::optional<std::size_t> point);

}  // namespace jointrig
