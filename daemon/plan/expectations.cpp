#include "daemon/plan/expectations.hpp"

#include <array>
#include <cmath>
#include <cstdio>
#include <utility>

#include "rt_core/core/field_error.hpp"

namespace jointrig {

namespace json = boost::json;

namespace {

std::string show(double v, const std::string& unit) {
  char buf[48];
  std::snprintf(buf, sizeof buf, "%.6g", v);
  return unit.empty() ? std::string(buf) : std::string(buf) + " " + unit;
}

json::value opt(const std::optional<double>& v) {
  return v && std::isfinite(*v) ? json::value(*v) : json::value(nullptr);
}

}  // namespace

std::string_view to_string(ExpectStatus s) {
  switch (s) {
    case ExpectStatus::pass:
      return "pass";
    case ExpectStatus::marginal:
      return "marginal";
    case ExpectStatus::fail:
      return "fail";
  }
  return "fail";
}

std::string metric_unit(std::string_view metric) {
  // A unit's suffix may hold several parts ("_Nm_A", "_Nms_rad", "_rad_s2"): the longest suffix
  // that the name ends with wins, so "kt_Nm_A" is in "N m/A", not in "A", whatever the order here.
  static constexpr std::array<std::pair<std::string_view, std::string_view>, 19> kSuffixes{{
      {"_kgm2_inv", "1/(kg m^2)"},
      {"_Nms_rad", "N m s/rad"},
      {"_Nm_rad", "N m/rad"},
      {"_rad_s2", "rad/s^2"},
      {"_rad_s", "rad/s"},
      {"_Nm_A", "N m/A"},
      {"_1_s", "1/s"},
      {"_Nms", "N m s"},
      {"_kgm2", "kg m^2"},
      {"_pct", "%"},
      {"_rad", "rad"},
      {"_deg", "deg"},
      {"_db", "dB"},
      {"_dB", "dB"},
      {"_hz", "Hz"},
      {"_Hz", "Hz"},
      {"_Nm", "N m"},
      {"_A", "A"},
      {"_s", "s"},
  }};
  std::string_view best_suffix;
  std::string_view best_unit;
  for (const auto& [suffix, unit] : kSuffixes) {
    if (metric.size() > suffix.size() && metric.ends_with(suffix) &&
        suffix.size() > best_suffix.size()) {
      best_suffix = suffix;
      best_unit = unit;
    }
  }
  return std::string(best_unit);
}

void check_limits(const ExpectLimits& l, const std::string& field) {
  if (!l.min && !l.max) throw FieldError(field, field + ": give min, max or both");
  if (l.min && !std::isfinite(*l.min)) {
    throw FieldError(field + ".min", field + ".min: must be a finite number");
  }
  if (l.max && !std::isfinite(*l.max)) {
    throw FieldError(field + ".max", field + ".max: must be a finite number");
  }
  if (l.min && l.max && *l.min > *l.max) {
    throw FieldError(field + ".max",
                     field + ".max: " + show(*l.max, "") + " is below min = " + show(*l.min, ""));
  }
  if (!std::isfinite(l.marginal) || l.marginal < 0.0) {
    throw FieldError(
        field + ".marginal",
        field + ".marginal: must be a finite number >= 0 (a band in the metric's unit)");
  }
  if (l.min && l.max && l.marginal > 0.0 && 2.0 * l.marginal >= *l.max - *l.min) {
    throw FieldError(field + ".marginal",
                     field + ".marginal: the band must be narrower than half of [min, max]");
  }
}

ExpectLimits limits_from_json(const json::object& o, const std::string& field) {
  ExpectLimits l;
  const auto read = [&](std::string_view key) -> std::optional<double> {
    const auto* v = o.if_contains(key);
    if (v == nullptr) return std::nullopt;
    if (!v->is_number()) {
      throw FieldError(field + "." + std::string(key),
                       field + "." + std::string(key) + ": must be a number");
    }
    return v->to_number<double>();
  };
  l.min = read("min");
  l.max = read("max");
  l.marginal = read("marginal").value_or(0.0);
  check_limits(l, field);
  return l;
}

ExpectResult evaluate(const std::string& metric, const ExpectLimits& limits,
                      std::optional<double> value) {
  ExpectResult r;
  r.metric = metric;
  r.unit = metric_unit(metric);
  r.limits = limits;
  r.value = value;
  // Appended piece by piece: GCC 12 warns falsely (-Wrestrict) on "[" + std::string&&.
  std::string range("[");
  range.append(limits.min ? show(*limits.min, r.unit) : std::string("-"));
  range.append(", ");
  range.append(limits.max ? show(*limits.max, r.unit) : std::string("-"));
  range.append("]");
  if (!value || !std::isfinite(*value)) {
    r.status = ExpectStatus::fail;
    r.reason = "not measured (the run gave no finite value), expected within " + range;
    return r;
  }
  const double v = *value;
  if (limits.min && v < *limits.min) {
    r.status = ExpectStatus::fail;
    r.reason = show(v, r.unit) + " is below the minimum " + show(*limits.min, r.unit);
  } else if (limits.max && v > *limits.max) {
    r.status = ExpectStatus::fail;
    r.reason = show(v, r.unit) + " is above the maximum " + show(*limits.max, r.unit);
  } else if (limits.marginal > 0.0 && ((limits.min && v < *limits.min + limits.marginal) ||
                                       (limits.max && v > *limits.max - limits.marginal))) {
    r.status = ExpectStatus::marginal;
    r.reason = show(v, r.unit) + " is within " + range + " but within the marginal band " +
               show(limits.marginal, r.unit) + " of a limit";
  } else {
    r.status = ExpectStatus::pass;
    r.reason = show(v, r.unit) + " is within " + range;
  }
  return r;
}

json::object to_json(const ExpectResult& r, std::optional<std::size_t> point) {
  return {
      {"metric", r.metric},
      {"unit", r.unit},
      {"point", point ? json::value(*point) : json::value(nullptr)},
      {"min", opt(r.limits.min)},
      {"max", opt(r.limits.max)},
      {"marginal", r.limits.marginal > 0.0 ? json::value(r.limits.marginal) : json::value(nullptr)},
      {"value", opt(r.value)},
      {"status", to_string(r.status)},
      {"passed", r.passed()},
      {"reason", r.reason}};
}

}  // namespace jointrig
