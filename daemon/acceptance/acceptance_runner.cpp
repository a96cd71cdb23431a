#include "daemon/acceptance/acceptance_runner.hpp"

#include <spdlog/spdlog.h>

#include <algorithm>
#include <stdexcept>

#include "daemon/acceptance/acceptance_records.hpp"
#include "daemon/acceptance/acceptance_run.hpp"
#include "daemon/results/run_records.hpp"
#include "web/json_text.hpp"

namespace jointrig::acceptance {

namespace json = boost::json;

namespace {

// The acceptance of an experiment, its recipe parsed from the stored text (hash checked).
struct Loaded {
  db::AcceptanceRecord acceptance;
  Recipe recipe;
};

Loaded load(db::Store& store, const db::ExperimentRecord& e, const TestLookup& lookup) {
  const auto a = store.acceptance_of_experiment(e.id);
  if (!a) {
    throw std::runtime_error("experiment " + std::to_string(e.id) +
                             " is of type acceptance but no acceptance names it");
  }
  const std::string& name = a->submitted.recipe_name;
  Recipe recipe = parse_recipe(a->submitted.recipe_text, "recipe " + name, name, lookup);
  if (recipe.sha256 != a->submitted.recipe_hash) {
    throw std::runtime_error("recipe " + name + ": the stored text's sha256 " + recipe.sha256 +
                             " is not the submitted " + a->submitted.recipe_hash);
  }
  recipe.source = "daemon recipe " + name;
  return {*a, std::move(recipe)};
}

}  // namespace

AcceptanceRunner::AcceptanceRunner(db::Store& store, DaemonRunner& daemon, Options options)
    : store_(store), daemon_(daemon), options_(std::move(options)) {
  if (!options_.lookup) options_.lookup = find_test;
}

void AcceptanceRunner::publish(const json::object& message) const {
  if (options_.publish) options_.publish(json_text(message));
}

RunSetup AcceptanceRunner::prepare(const db::ExperimentRecord& e) {
  if (e.type != kAcceptanceType) return daemon_.prepare(e);
  (void)load(store_, e, options_.lookup);  // refuses an acceptance that cannot run, unrun
  return daemon_.job_setup();
}

ExperimentOutcome AcceptanceRunner::run(const db::ExperimentRecord& e, const RunContext& ctx) {
  if (e.type != kAcceptanceType) return daemon_.run(e, ctx);
  const Loaded loaded = load(store_, e, options_.lookup);
  const db::AcceptanceRecord& a = loaded.acceptance;
  const db::JointRecord joint = store_.joint(a.submitted.serial);
  std::optional<db::CalibrationRecord> calibration;
  for (const auto& c : store_.calibrations(a.submitted.serial)) {
    if (c.version == a.submitted.calibration_version) calibration = c;
  }
  json::object joint_record = joint_json(joint, calibration);
  joint_record.erase("created_at");
  publish(acceptance_state_event(a.id, "running", nullptr));

  const RigProfile& profile = daemon_.profile();
  ExperimentOutcome outcome = daemon_.run_job(e, ctx, [&](RunExecutor& executor) {
    const ReportSink sink = [&](const json::object& r) {
      const std::string kind(r.at("record").as_string());
      std::string verdict;
      if (kind == "measurement" || kind == "verdict") {
        verdict = std::string(r.at("verdict").as_string());
      }
      store_.add_acceptance_record(a.id, kind, verdict, json_text(r));
      publish(json::object{{"type", "acceptance"}, {"id", a.id}, {"record", r}});
    };
    const AcceptanceOutcome out =
        run_acceptance({loaded.recipe, profile, options_.profile_toml, executor, options_.lookup,
                        joint_record, options_.software_version, ctx.stop, std::nullopt, sink});
    const BatteryResult& r = out.result;
    std::string reasons;
    for (const auto& s : r.reasons) reasons += (reasons.empty() ? "" : "; ") + s;
    ExperimentOutcome o;
    o.message = "acceptance " + std::to_string(a.id) + ": " + std::string(to_string(r.verdict)) +
                (reasons.empty() ? "" : ": " + reasons);
    switch (r.verdict) {
      case BatteryVerdict::pass:
      case BatteryVerdict::marginal:
        o.kind = ExperimentOutcome::Kind::completed;
        break;
      case BatteryVerdict::fail:
        o.kind = ExperimentOutcome::Kind::failed;
        break;
      case BatteryVerdict::error: {
        const auto tripped = std::find_if(r.tests.begin(), r.tests.end(),
                                          [](const TestResult& t) { return t.trip.has_value(); });
        if (tripped != r.tests.end()) {
          o.kind = ExperimentOutcome::Kind::tripped;
          o.trip = trip_record(*tripped->trip);
        } else if (ctx.stop.stop_requested()) {
          o.kind = ExperimentOutcome::Kind::cancelled;
        } else {
          o.kind = ExperimentOutcome::Kind::failed;
        }
        break;
      }
    }
    return o;
  });
  // An abort or a stop has written its own state already; else the scheduler writes this one.
  // Telling the stream never changes the outcome.
  try {
    db::AcceptanceRecord now = store_.acceptance(a.id);
    if (now.status == db::ExperimentStatus::running) {
      switch (outcome.kind) {
        case ExperimentOutcome::Kind::completed:
          now.status = db::ExperimentStatus::completed;
          break;
        case ExperimentOutcome::Kind::failed:
          now.status = db::ExperimentStatus::failed;
          break;
        case ExperimentOutcome::Kind::tripped:
          now.status = db::ExperimentStatus::tripped;
          break;
        case ExperimentOutcome::Kind::cancelled:
          now.status = db::ExperimentStatus::cancelled;
          break;
      }
    }
    publish(acceptance_state_event(a.id, acceptance_state(now.status), acceptance_verdict(now)));
  } catch (const std::exception& ex) {
    spdlog::error("acceptance {}: cannot tell the stream its end: {}", a.id, ex.what());
  }
  return outcome;
}

}  // namespace jointrig::acceptance
