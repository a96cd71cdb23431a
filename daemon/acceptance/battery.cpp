#include "daemon/acceptance/battery.hpp"

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <ctime>
#include <exception>
#include <utility>

namespace jointrig::acceptance {

namespace json = boost::json;

namespace {

using Clock = std::chrono::steady_clock;

double seconds_since(Clock::time_point t0) {
  return std::chrono::duration<double>(Clock::now() - t0).count();
}

std::string utc_now() {
  const std::time_t t = std::chrono::system_clock::to_time_t(std::chrono::system_clock::now());
  std::tm tm{};
  gmtime_r(&t, &tm);
  std::array<char, 32> buf{};
  std::strftime(buf.data(), buf.size(), "%Y-%m-%dT%H:%M:%SZ", &tm);
  return buf.data();
}

json::value finite_or_null(std::optional<double> v) {
  return v && std::isfinite(*v) ? json::value(*v) : json::value(nullptr);
}

json::array numbers(const std::vector<double>& v) {
  json::array a;
  a.reserve(v.size());
  for (const double x : v) a.push_back(finite_or_null(x));
  return a;
}

json::object plot_json(const Plot& p) {
  json::array series;
  for (const auto& s : p.series) {
    series.push_back(json::object{{"name", s.name}, {"x", numbers(s.x)}, {"y", numbers(s.y)}});
  }
  return {{"id", p.id},
          {"title", p.title},
          {"x_label", p.x_label},
          {"y_label", p.y_label},
          {"series", std::move(series)}};
}

// Forwards runs to the battery's executor, counts the ticks they ran, and ends the running run
// (through the loop's ramp to zero) when the battery is aborted.
class BatteryExecutor final : public RunExecutor {
 public:
  BatteryExecutor(RunExecutor& inner, std::stop_token stop)
      : inner_(inner), stop_(std::move(stop)) {}
  [[nodiscard]] const Rig& rig() const override { return inner_.rig(); }
  void execute(PreparedRun& run) override {
    const std::stop_callback abort(stop_, [&run] { run.abort.store(true); });
    inner_.execute(run);
    ticks += run.outcome.ticks;
  }
  std::uint64_t ticks = 0;

 private:
  RunExecutor& inner_;
  std::stop_token stop_;
};

}  // namespace

std::string_view to_string(BatteryVerdict v) {
  switch (v) {
    case BatteryVerdict::pass:
      return "pass";
    case BatteryVerdict::marginal:
      return "marginal";
    case BatteryVerdict::fail:
      return "fail";
    case BatteryVerdict::error:
      return "error";
  }
  return "error";
}

json::object measurement_record(const MeasurementResult& m) {
  const ExpectResult& r = m.result;
  return {
      {"record", "measurement"},
      {"test", m.test},
      {"name", r.metric},
      {"unit", r.unit},
      {"value", finite_or_null(r.value)},
      {"low", finite_or_null(r.limits.min)},
      {"high", finite_or_null(r.limits.max)},
      {"marginal", r.limits.marginal > 0.0 ? json::value(r.limits.marginal) : json::value(nullptr)},
      {"verdict", to_string(r.status)},
      {"reason", r.reason},
      {"detail", m.detail}};
}

BatteryResult run_battery(const BatteryInput& in, const ReportSink& sink) {
  const auto t_battery = Clock::now();
  BatteryResult out;
  BatteryExecutor executor(in.executor, in.stop);
  const double period_s = in.profile.period_s;

  sink({{"record", "header"},
        {"format", kReportFormat},
        {"serial", in.joint.contains("serial") ? in.joint.at("serial") : json::value("")},
        {"joint", in.joint},
        {"recipe", recipe_json(in.recipe)},
        {"software_version", in.software_version},
        {"profile", {{"name", in.profile.name}, {"source", in.profile.source}}},
        {"tests",
         [&] {
           json::array names;
           for (const auto& t : in.recipe.tests) names.emplace_back(t.name);
           return names;
         }()},
        {"started_at", utc_now()}});

  bool stopped = false;  // an error, abort or failed gate: the rest is skipped
  for (const RecipeTest& rt : in.recipe.tests) {
    TestResult tr;
    tr.name = rt.name;
    const AcceptanceTest* test = in.lookup(rt.name);
    tr.gate = test != nullptr && test->is_gate();
    if (stopped) {
      out.tests.push_back(std::move(tr));
      continue;
    }
    if (in.stop.stop_requested()) {
      out.reasons.push_back("aborted before " + rt.name);
      stopped = true;
      out.tests.push_back(std::move(tr));
      continue;
    }
    if (test == nullptr) {  // the recipe was read with another lookup
      tr.status = TestResult::Status::error;
      tr.error = "unknown test '" + rt.name + "'";
    }

    const auto t_test = Clock::now();
    const std::uint64_t ticks_before = executor.ticks;
    std::optional<TestOutput> output;
    if (test != nullptr) {
      TestContext ctx{in.profile,  executor,       in.stop,
                      rt.settings, out.identified, in.recipe.controller};
      try {
        output = test->run(ctx);
        tr.status = TestResult::Status::ok;
      } catch (const TestError& e) {
        tr.status = TestResult::Status::error;
        tr.error = e.what();
        tr.trip = e.trip();
      } catch (const std::exception& e) {
        tr.status = TestResult::Status::error;
        tr.error = std::string("the test failed unexpectedly: ") + e.what();
      }
    }
    tr.wall_time_s = seconds_since(t_test);
    tr.sim_time_s = static_cast<double>(executor.ticks - ticks_before) * period_s;

    if (tr.status == TestResult::Status::error) {
      const bool aborted = in.stop.stop_requested();
      sink({{"record", "test_error"},
            {"test", rt.name},
            {"reason", tr.error},
            {"trip", tr.trip ? json::value(trip_json(*tr.trip)) : json::value(nullptr)},
            {"aborted", aborted},
            {"wall_time_s", tr.wall_time_s},
            {"sim_time_s", tr.sim_time_s}});
      out.reasons.push_back(rt.name + ": " + (aborted ? "aborted: " : "could not run: ") +
                            tr.error);
      stopped = true;
      out.tests.push_back(std::move(tr));
      continue;
    }

    bool gate_failed = false;
    for (const MeasurementLimits& ml : rt.measures) {
      MeasurementResult mr;
      mr.test = rt.name;
      const auto it = std::find_if(output->measurements.begin(), output->measurements.end(),
                                   [&](const Measurement& m) { return m.name == ml.name; });
      std::optional<double> value;
      std::string unit_problem;
      if (it == output->measurements.end()) {
        mr.detail = "the test did not return this measurement";
      } else {
        value = it->value;
        mr.detail = it->detail;
        if (!it->unit.empty() && it->unit != ml.unit) {
          unit_problem =
              "the test gave it in '" + it->unit + "', the recipe's unit is '" + ml.unit + "'";
        }
      }
      mr.result = evaluate(ml.name, ml.limits, unit_problem.empty() ? value : std::nullopt);
      mr.result.value = value;
      if (!unit_problem.empty()) mr.result.reason = unit_problem;
      if (mr.result.status == ExpectStatus::fail) {
        out.reasons.push_back(rt.name + "." + ml.name + ": " + mr.result.reason);
        gate_failed = gate_failed || tr.gate;
      }
      sink(measurement_record(mr));
      out.measurements.push_back(std::move(mr));
    }
    for (const auto& [k, v] : output->identified) out.identified[k] = v;
    json::array plots;
    for (const auto& p : output->plots) plots.push_back(plot_json(p));
    sink({{"record", "test"},
          {"test", rt.name},
          {"gate", tr.gate},
          {"status", gate_failed ? "gate_failed" : "ok"},
          {"identified", output->identified},
          {"plots", std::move(plots)},
          {"wall_time_s", tr.wall_time_s},
          {"sim_time_s", tr.sim_time_s}});
    if (gate_failed) {
      out.reasons.push_back("gate " + rt.name + " failed: the battery stopped");
      stopped = true;
    }
    out.tests.push_back(std::move(tr));
  }

  json::array skipped;
  for (const auto& t : out.tests) {
    if (t.status == TestResult::Status::skipped) skipped.emplace_back(t.name);
  }
  if (!skipped.empty()) {
    std::string names;
    for (const auto& s : skipped) names += (names.empty() ? "" : ", ") + std::string(s.as_string());
    out.reasons.push_back("not run: " + names);
  }
  std::size_t n_pass = 0;
  std::size_t n_marginal = 0;
  std::size_t n_fail = 0;
  for (const auto& m : out.measurements) {
    switch (m.result.status) {
      case ExpectStatus::pass:
        ++n_pass;
        break;
      case ExpectStatus::marginal:
        ++n_marginal;
        break;
      case ExpectStatus::fail:
        ++n_fail;
        break;
    }
  }
  if (stopped) {
    out.verdict = BatteryVerdict::error;
  } else if (n_fail > 0) {
    out.verdict = BatteryVerdict::fail;
  } else if (n_marginal > 0) {
    out.verdict = BatteryVerdict::marginal;
  } else {
    out.verdict = BatteryVerdict::pass;
  }
  out.sim_time_s = static_cast<double>(executor.ticks) * period_s;
  out.wall_time_s = seconds_since(t_battery);
  json::array reasons;
  for (const auto& r : out.reasons) reasons.emplace_back(r);
  sink({{"record", "verdict"},
        {"verdict", to_string(out.verdict)},
        {"reasons", std::move(reasons)},
        {"counts", {{"pass", n_pass}, {"marginal", n_marginal}, {"fail", n_fail}}},
        {"skipped", std::move(skipped)},
        {"identified", out.identified},
        {"wall_time_s", out.wall_time_s},
        {"sim_time_s", out.sim_time_s},
        {"finished_at", utc_now()}});
  return out;
}

}  // namespace jointrig::acceptance
