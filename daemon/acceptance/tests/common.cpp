#include "daemon/acceptance/tests/common.hpp"

#include <algorithm>
#include <boost/json/serialize.hpp>
#include <cmath>
#include <limits>

namespace jointrig::acceptance::detail {

namespace json = boost::json;

ExperimentResult run_plan(const TestContext& ctx, const json::object& plan) {
  if (ctx.stop.stop_requested()) throw TestError("aborted");
  std::shared_ptr<const ExperimentPlan> parsed;
  try {
    parsed = for_profile(parse_plan(json::serialize(plan)), ctx.profile);
    check_plan(*parsed, ctx.profile);
  } catch (const PlanError& e) {
    throw TestError(std::string("the test's plan was refused: ") + e.what());
  }
  ExperimentResult r = run_experiment(*parsed, ctx.profile, ctx.executor, KeptChannels::all);
  if (r.trip) throw TestError(trip_text(*r.trip), r.trip);
  for (const auto& run : r.runs) {
    if (run.outcome.end != LoopOutcome::End::completed) {
      throw TestError(run.outcome.end == LoopOutcome::End::aborted
                          ? "aborted"
                          : "the rig faulted during a run");
    }
  }
  if (r.runs.empty()) throw TestError("the plan ran no run");
  if (ctx.stop.stop_requested()) throw TestError("aborted");
  return r;
}

json::object free_load_rig(const TestContext& ctx) {
  // Only a simulated rig runs faster than real time and takes rig overrides.
  if (!ctx.executor.rig().can_run_fast()) return {};
  return {{"environment", {{"mode", "none"}}}};
}

void free_load(const TestContext& ctx, json::object& plan) {
  json::object rig = free_load_rig(ctx);
  if (!rig.empty()) plan["rig"] = std::move(rig);
}

double identified_or(const TestContext& ctx, const char* key, double fallback) {
  if (const auto* v = ctx.identified.if_contains(key); v != nullptr && v->is_number()) {
    const double d = v->to_number<double>();
    if (std::isfinite(d)) return d;
  }
  return fallback;
}

double setting_or(const TestContext& ctx, const char* key, double fallback) {
  const auto* v = ctx.settings.if_contains(key);
  if (v == nullptr) return fallback;
  if (v->is_number()) {
    const double d = v->to_number<double>();
    if (std::isfinite(d)) return d;
  }
  throw TestError(std::string("setting ") + key + ": must be a finite number");
}

std::string text_setting_or(const TestContext& ctx, const char* key, const std::string& fallback) {
  const auto* v = ctx.settings.if_contains(key);
  if (v == nullptr) return fallback;
  if (v->is_string() && !v->as_string().empty()) return std::string(v->as_string());
  throw TestError(std::string("setting ") + key + ": must be a non-empty string");
}

double torque_offset(const TestContext& ctx) {
  return identified_or(ctx, "torque_offset_Nm", 0.0);
}

double torque_constant(const TestContext& ctx) {
  return identified_or(ctx, "Kt_Nm_A", ctx.profile.plant.Kt_Nm_A);
}

double mean(std::span<const double> v) {
  if (v.empty()) return std::numeric_limits<double>::quiet_NaN();
  double s = 0.0;
  for (const double x : v) s += x;
  return s / static_cast<double>(v.size());
}

double rms_about_mean(std::span<const double> v) {
  const double m = mean(v);
  double s = 0.0;
  for (const double x : v) s += (x - m) * (x - m);
  return v.empty() ? m : std::sqrt(s / static_cast<double>(v.size()));
}

Line fit_line(std::span<const double> x, std::span<const double> y) {
  Line l;
  const std::size_t n = std::min(x.size(), y.size());
  if (n < 2) return l;
  const double mx = mean(x.first(n));
  const double my = mean(y.first(n));
  double sxx = 0.0;
  double sxy = 0.0;
  for (std::size_t i = 0; i < n; ++i) {
    sxx += (x[i] - mx) * (x[i] - mx);
    sxy += (x[i] - mx) * (y[i] - my);
  }
  if (!(sxx > 0.0)) return l;
  l.slope = sxy / sxx;
  l.intercept = my - l.slope * mx;
  l.ok = std::isfinite(l.slope) && std::isfinite(l.intercept);
  return l;
}

std::vector<double> every(std::span<const double> v, std::size_t n) {
  std::vector<double> out;
  out.reserve(v.size() / n + 1);
  for (std::size_t i = 0; i < v.size(); i += n) out.push_back(v[i]);
  return out;
}

PlotSeries time_series(const std::string& name, std::span<const double> v, double period_s,
                       double from_s, double to_s, std::size_t points) {
  PlotSeries s{name, {}, {}};
  const auto k0 = std::min(v.size(), static_cast<std::size_t>(std::max(0.0, from_s / period_s)));
  const auto k1 = std::min(v.size(), static_cast<std::size_t>(std::max(0.0, to_s / period_s)));
  const std::size_t step =
      std::max<std::size_t>(1, (k1 - std::min(k0, k1)) / std::max<std::size_t>(1, points));
  for (std::size_t k = k0; k < k1; k += step) {
    s.x.push_back(static_cast<double>(k) * period_s);
    s.y.push_back(v[k]);
  }
  return s;
}

Measurement measured(const std::string& name, const std::string& unit, double value,
                     std::string detail) {
  if (!std::isfinite(value)) return not_measured(name, unit, detail + " (not finite)");
  return {name, unit, value, std::move(detail)};
}

Measurement not_measured(const std::string& name, const std::string& unit, std::string why) {
  return {name, unit, std::nullopt, std::move(why)};
}

}  // namespace jointrig::acceptance::detail
