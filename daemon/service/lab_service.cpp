#include "daemon/service/lab_service.hpp"

#include <fcntl.h>
#include <spdlog/spdlog.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <limits>
#include <memory>
#include <numbers>
#include <span>

#include "daemon/acceptance/acceptance_records.hpp"
#include "daemon/engine/rig_check_json.hpp"
#include "daemon/plan/analysis_document.hpp"
#include "daemon/plan/design_document.hpp"
#include "daemon/plan/plan.hpp"
#include "daemon/plan/stability_check.hpp"
#include "daemon/results/hdf5_export.hpp"
#include "daemon/results/run_records.hpp"
#include "db/errors.hpp"
#include "rt_core/analysis/drivability.hpp"
#include "rt_core/analysis/frequency_response.hpp"
#include "rt_core/analysis/joint_loop.hpp"
#include "rt_core/experiment/frf.hpp"
#include "web/api_error.hpp"
#include "web/json_text.hpp"
#include "web/sample_stream.hpp"

namespace jointrig {

namespace json = boost::json;
using web::ApiError;

namespace {

// What a viewer may ask of the HTTP threads: the heaviest request (drivability, 4 functions at
// each of 8 ratios x 5000 points) takes 0.1 to 0.3 s of CPU and makes 10 MB of JSON
// (tests/bench/analysis_document_bench.cpp).
constexpr AnalysisLimits kAnalysisLimits{5000, 8};

// Runs `f`, translating the daemon's typed errors into API errors.
template <class F>
auto api(F&& f) -> decltype(f()) {
  try {
    return f();
  } catch (const PlanError& e) {
    throw ApiError::bad_request(e.what(), e.field());
  } catch (const QueueFull& e) {
    throw ApiError(409, "queue_full", e.what());
  } catch (const db::NotFound& e) {
    throw ApiError::not_found(e.what());
  } catch (const db::Conflict& e) {
    throw ApiError::conflict(e.what());
  }
}

json::value parse_or_null(const std::string& text) {
  if (text.empty()) return nullptr;
  boost::system::error_code ec;
  json::value v = json::parse(text, ec);
  return ec ? json::value(nullptr) : v;
}

json::value text_or_null(const std::string& s) {
  return s.empty() ? json::value(nullptr) : json::value(s);
}

// |h| [dB]; null where it is not finite (JSON has no infinity).
json::value db_or_null(std::complex<double> h) {
  const double v = 20.0 * std::log10(std::abs(h));
  return std::isfinite(v) ? json::value(v) : json::value(nullptr);
}

// The analytic G_bf = a_l / tau_l^ext (2.7) of a run at w [rad/s], and what it is: the plan's
// controller, designed for the profile's nominal plant as the run designed it, closed around the
// linear nominal plant (rt_core/analysis/joint_loop.hpp) in discrete time at the control period,
// with the run's environment: a free load for mode "none", the spring K_e of the run's rig
// configuration for "bilateral" (as K_e / K_en). A unilateral wall has no linear model (the load
// leaves it and comes back): no curve, the note says why.
struct AnalyticGbf {
  std::vector<std::complex<double>> h;  ///< empty: none
  std::string note;
};

AnalyticGbf analytic_gbf(const ExperimentPlan& plan, const RigProfile& profile,
                         const std::vector<double>& w) {
  const SimConfig sim = sim_config_for(plan, profile).effective();
  const std::string& c = plan.controller.type;
  if (sim.environment.mode == EnvironmentMode::unilateral) {
    return {{},
            "none: a unilateral wall is not linear (run with the environment's mode none or "
            "bilateral, or the ideal rig, for an analytic curve)"};
  }
  analysis::JointLoopOptions o;
  o.ke_ratio = 0.0;
  std::string environment = "free load";
  if (sim.environment.mode == EnvironmentMode::bilateral) {
    const double ken = analysis::nominal_ke(plan.controller, profile.plant);
    o.ke_ratio = sim.environment.Ke_Nm_rad / ken;
    environment = "K_e = " + std::to_string(sim.environment.Ke_Nm_rad) +
                  " N m/rad = " + std::to_string(o.ke_ratio) + " K_en";
  }
  const Diagram loop = analysis::joint_loop(plan.controller, profile.plant, profile.period_s, o);
  const auto m = analysis::drivability_matrix(loop, profile.period_s);
  return {analysis::FrequencyResponse(m.G_bf).siso(w),
          c + " on the linear nominal plant of profile " + profile.name + ", " + environment +
              ", discrete at Ts"};
}

}  // namespace

LabService::LabService(db::Store& store, Scheduler& scheduler, DaemonRunner& runner,
                       const web::Authenticator& auth, std::string version,
                       std::function<void(const std::string&)> publish)
    : store_(store),
      scheduler_(scheduler),
      runner_(runner),
      auth_(auth),
      version_(std::move(version)),
      publish_(std::move(publish)) {}

// The stream carries the queue's summary, not its order: a message costs the same whatever the
// queue's length (a page that shows the order reads GET /queue).
void LabService::event(const std::string& name, std::optional<std::int64_t> id) {
  if (!publish_) return;
  json::object o{{"type", "queue"}, {"event", name}, {"queue", queue_summary()}};
  o["id"] = id ? json::value(*id) : json::value(nullptr);
  publish_(json_text(o));
}

std::optional<db::RunRecord> LabService::last_run(std::int64_t id) {
  const auto runs = store_.runs(id);
  if (runs.empty()) return std::nullopt;
  return runs.back();
}

json::object LabService::experiment_json(const db::ExperimentRecord& stored) {
  if (!db::is_final(stored.status)) {
    // `running` in the file but ended in memory: the store refused its end (Scheduler).
    if (stored.status == db::ExperimentStatus::running) {
      if (const auto end = scheduler_.unstored_end(stored.id)) {
        db::ExperimentRecord e = stored;
        e.status = db::ExperimentStatus::failed;
        e.message = "the end of this run is not stored: " + end->error + ". It ended " +
                    std::string(db::to_string(end->status)) +
                    (end->message.empty() ? std::string() : " (" + end->message + ")") +
                    "; its metrics and verdict are kept in memory and written again while the "
                    "queue is idle, and it becomes interrupted if the daemon stops first";
        return build_experiment_json(e);
      }
    }
    return build_experiment_json(stored);
  }
  const db::ExperimentRecord& e = stored;
  {
    const std::lock_guard lock(cache_mutex_);
    if (const auto it = final_documents_.find(e.id); it != final_documents_.end()) {
      return it->second;
    }
  }
  json::object o = build_experiment_json(e);
  const std::lock_guard lock(cache_mutex_);
  if (final_documents_.size() >= kMaxCachedDocuments) final_documents_.clear();
  final_documents_.emplace(e.id, o);
  return o;
}

json::object LabService::build_experiment_json(const db::ExperimentRecord& e) {
  json::object o{{"id", e.id},
                 {"type", e.type},
                 {"status", std::string(db::to_string(e.status))},
                 {"plan", parse_or_null(e.plan_json)},
                 {"submitted_by", e.submitted_by},
                 {"created_at", text_or_null(e.created_at)},
                 {"started_at", text_or_null(e.started_at)},
                 {"finished_at", text_or_null(e.finished_at)},
                 {"message", text_or_null(e.message)},
                 {"error", e.status == db::ExperimentStatus::failed ? text_or_null(e.message)
                                                                    : json::value(nullptr)}};
  o["queue_position"] = e.queue_position ? json::value(*e.queue_position) : json::value(nullptr);
  o["rerun_of"] = e.rerun_of ? json::value(*e.rerun_of) : json::value(nullptr);
  o["run"] = nullptr;
  o["metrics"] = nullptr;
  o["trip"] = nullptr;
  o["verdict"] = nullptr;
  o["expectations"] = json::array();
  o["warnings"] = json::array();
  if (const auto run = last_run(e.id)) {
    json::array channels;
    for (const auto& c : store_.channels(run->id)) channels.emplace_back(c);
    json::value doc = parse_or_null(store_.metrics(run->id).value_or(""));
    o["run"] = {{"id", run->id},
                {"seed", run->info.seed},
                {"software_version", run->info.software_version},
                {"gains", parse_or_null(run->info.gains_json)},
                {"channels", std::move(channels)},
                {"period_s", period_of(*run)},
                {"profile", runner_.profile().name}};
    o["run"].as_object()["timing"] = nullptr;
    o["run"].as_object()["samples"] = nullptr;  // known when the run has ended
    if (const auto t = store_.timing(run->id)) {
      o["run"].as_object()["samples"] = t->recorded_frames;
      json::object timing = timing_json(*t);
      timing["recorded_frames"] = t->recorded_frames;
      timing["dropped_frames"] = t->dropped_frames;
      o["run"].as_object()["timing"] = std::move(timing);
    }
    if (doc.is_object() && doc.as_object().contains("metrics")) {
      const json::object& d = doc.as_object();
      json::object m = d.at("metrics").as_object();
      m["type"] = e.type;
      o["metrics"] = std::move(m);
      if (const auto* v = d.if_contains("verdict")) o["verdict"] = *v;
      if (const auto* x = d.if_contains("expectations")) o["expectations"] = *x;
      if (const auto* w = d.if_contains("warnings")) o["warnings"] = *w;
    }
    // The verdict agrees with the state: what failed the run after its document was written
    // (unstored samples, an abort, an interruption) is a reason too.
    const bool ended =
        e.status == db::ExperimentStatus::completed || e.status == db::ExperimentStatus::failed ||
        e.status == db::ExperimentStatus::tripped || e.status == db::ExperimentStatus::cancelled ||
        e.status == db::ExperimentStatus::interrupted;
    if (ended) {
      if (!o["verdict"].is_object()) {
        o["verdict"] = {{"passed", false}, {"reasons", json::array()}};
      }
      json::object& v = o["verdict"].as_object();
      json::array& reasons = v["reasons"].as_array();
      if (e.status != db::ExperimentStatus::completed && reasons.empty()) {
        reasons.emplace_back(std::string(db::to_string(e.status)) +
                             (e.message.empty() ? std::string() : ": " + e.message));
      }
      v["passed"] = reasons.empty();
    }
    const auto trips = store_.trips(run->id);
    if (!trips.empty()) {
      o["trip"] = {{"state", "tripped"},
                   {"reason", trips.back().reason},
                   {"tick", trips.back().tick},
                   {"value", trips.back().value},
                   {"detail", nullptr}};
    }
  }
  return o;
}

json::value LabService::health() {
  return {{"status", "ok"},
          {"version", version_},
          {"auth", auth_.mode() == web::AuthMode::tokens},
          {"rig", runner_.rig_name()},
          {"profile", runner_.profile().name},
          {"supervisor", runner_.supervisor_json()},
          {"queue", queue()}};
}

json::value LabService::rig() {
  return runner_.rig_json();
}

json::value LabService::submit(const json::value& plan_value, const std::string& who) {
  return api([&] {
    const RigProfile& profile = runner_.profile();
    const auto plan = for_profile(plan_from_json(plan_value), profile);
    check_plan(*plan, profile);
    check_stability_of(*plan, who);
    const std::int64_t id =
        scheduler_.submit(std::string(to_string(plan->type)), json_text(plan_value), who);
    event("submitted", id);
    return json::value(experiment_json(store_.experiment(id)));
  });
}

void LabService::check_stability_of(const ExperimentPlan& plan, const std::string& who) const {
  const StabilityReport report = check_stability(plan, runner_.profile());
  if (!report.refuses()) return;
  if (!plan.override_stability) {
    throw ApiError(409, "unstable",
                   "stability: " + report.summary +
                       ". Use design options that keep the loop stable (the profile's [design] "
                       "section, jointrig analyze --discrete), or an admin may submit the plan "
                       "with \"override_stability\": true",
                   "controller");
  }
  spdlog::warn("stability check overridden by {}: {}", who, report.summary);
}

json::value LabService::list(const web::ListQuery& q) {
  return api([&] {
    db::ExperimentFilter f;
    if (q.status) f.status = db::parse_status(*q.status);
    f.type = q.type;
    f.limit = static_cast<std::int64_t>(q.limit);
    f.offset = static_cast<std::int64_t>(
        std::min<std::size_t>(q.offset, std::numeric_limits<std::int64_t>::max()));
    const db::ExperimentPage page = store_.experiment_page(f);
    json::array items;
    for (const auto& e : page.items) items.push_back(experiment_json(e));
    return json::value{{"items", std::move(items)},
                       {"total", page.total},
                       {"limit", q.limit},
                       {"offset", q.offset}};
  });
}

std::string LabService::list_body(const web::ListQuery& q) {
  const std::string key = q.status.value_or("") + '\n' + q.type.value_or("") + '\n' +
                          std::to_string(q.limit) + '\n' + std::to_string(q.offset);
  // Read before building: a write while building leaves the entry stale, never wrong.
  const std::int64_t revision = store_.revision();
  {
    const std::lock_guard lock(cache_mutex_);
    for (const auto& c : lists_) {
      if (c.key == key && c.revision == revision) return c.body;
    }
  }
  std::string body = json_text(list(q));
  const std::lock_guard lock(cache_mutex_);
  const auto same =
      std::find_if(lists_.begin(), lists_.end(), [&](const CachedList& c) { return c.key == key; });
  if (same != lists_.end()) {
    *same = {key, revision, body};
  } else {
    if (lists_.size() >= kMaxCachedLists) lists_.erase(lists_.begin());
    lists_.push_back({key, revision, body});
  }
  return body;
}

json::value LabService::get(std::int64_t id) {
  return api([&] { return json::value(experiment_json(store_.experiment(id))); });
}

json::value LabService::cancel(std::int64_t id, const std::string& /*who*/) {
  return api([&] {
    scheduler_.cancel(id);
    event("cancelled", id);
    if (const auto a = publish_ ? store_.acceptance_of_experiment(id) : std::nullopt) {
      publish_(json_text(acceptance::acceptance_state_event(a->id, "cancelled", nullptr)));
    }
    return get(id);
  });
}

json::value LabService::abort(std::int64_t id, const std::string& /*who*/) {
  return api([&] {
    scheduler_.abort(id);
    event("cancelled", id);
    return get(id);
  });
}

json::value LabService::rerun(std::int64_t id, const std::string& who) {
  return api([&] {
    const auto original = store_.experiment(id);
    if (original.type == acceptance::kAcceptanceType) {
      throw ApiError::conflict("experiment " + std::to_string(id) +
                               " is an acceptance: queue a new one with POST /api/v1/acceptance "
                               "(it checks the joint's calibration again)");
    }
    const RigProfile& profile = runner_.profile();
    check_stability_of(*for_profile(parse_plan(original.plan_json), profile), who);
    const std::int64_t copy = scheduler_.rerun(id, who);
    event("submitted", copy);
    return get(copy);
  });
}

json::object LabService::queue_summary() {
  const auto running = scheduler_.current();
  const auto [cause, reason] = scheduler_.paused_reason();
  return {{"paused", scheduler_.paused()},
          {"paused_cause", cause.empty() ? json::value(nullptr) : json::value(cause)},
          {"paused_reason", reason.empty() ? json::value(nullptr) : json::value(reason)},
          {"running", running ? json::value(*running) : json::value(nullptr)},
          {"length", scheduler_.queued()},
          {"max_queued", scheduler_.max_queued()}};
}

// From the scheduler's memory, never the store: the e-stop's answer carries it (health()).
json::value LabService::queue() {
  const auto [order_ids, running] = scheduler_.queue_state();
  json::object q = queue_summary();
  q["running"] = running ? json::value(*running) : json::value(nullptr);
  q["length"] = order_ids.size();
  json::array order;
  order.reserve(order_ids.size());
  for (const auto id : order_ids) order.emplace_back(id);
  q["order"] = std::move(order);
  return q;
}

json::value LabService::pause(const std::string& who) {
  scheduler_.pause("paused by " + who, "operator");
  event("paused", std::nullopt);
  return queue();
}

json::value LabService::resume(const std::string& /*who*/) {
  if (runner_.tripped()) {
    throw ApiError::conflict("the rig is tripped: an admin must reset it before the queue resumes");
  }
  scheduler_.resume();
  event("resumed", std::nullopt);
  return queue();
}

json::value LabService::move(std::int64_t id, std::size_t position, const std::string& /*who*/) {
  return api([&] {
    try {
      scheduler_.move(id, position);
    } catch (const std::invalid_argument& e) {
      throw ApiError::bad_request(e.what(), "position");
    }
    event("moved", id);
    return queue();
  });
}

double LabService::period_of(const db::RunRecord& run) const {
  // A run from before the store kept periods, and with no samples: nothing to stamp but the
  // profile's.
  return run.info.period_s > 0.0 ? run.info.period_s : runner_.profile().period_s;
}

namespace {

// Reads rows of `names` from sample `next` on (next - first is a multiple of the decimation),
// whole stored windows until at least `min_rows` rows are out; a gap before a stored window
// reads as NaN. Appends to `columns` (one per name) and returns the next sample index.
std::size_t read_rows(db::Store& store, std::int64_t run_id, const std::vector<std::string>& names,
                      std::size_t next, std::size_t last, std::size_t decimate,
                      std::size_t min_rows, std::vector<std::vector<double>>& columns) {
  const auto to_index = [](std::size_t i) {
    return static_cast<std::int64_t>(
        std::min<std::size_t>(i, std::numeric_limits<std::int64_t>::max()));
  };
  std::size_t rows = 0;
  store.visit_samples(
      run_id, names,
      [&](const db::SampleWindow& w) {
        const auto start = static_cast<std::size_t>(w.first_sample);
        const std::size_t end = start + w.count;
        for (; next < start && next <= last; next += decimate, ++rows) {
          for (auto& col : columns) col.push_back(std::nan(""));
        }
        for (; next >= start && next < end && next <= last; next += decimate, ++rows) {
          for (std::size_t c = 0; c < names.size(); ++c) {
            columns[c].push_back(w.columns[c][next - start]);
          }
        }
        return next <= last && rows < min_rows;
      },
      to_index(next), to_index(last));
  return next;
}

// A download's view of one run's samples: a few stored windows per read, each read on a
// connection leased for it alone (db::Store::visit_samples), so that a download of any length
// holds at most a window's rows in memory.
class StoreSampleSource : public web::SampleSource {
 public:
  StoreSampleSource(db::Store& store, std::int64_t run_id, web::SampleSet header, std::size_t last)
      : store_(store), run_id_(run_id), header_(std::move(header)), last_(last) {}
  [[nodiscard]] const web::SampleSet& header() const override { return header_; }
  std::size_t read(std::optional<std::size_t> channel, std::size_t row,
                   web::SampleSet& block) override {
    block.period_s = header_.period_s;
    block.decimate = header_.decimate;
    block.channels =
        channel ? std::vector<std::string>{header_.channels.at(*channel)} : header_.channels;
    block.columns.assign(block.channels.size(), {});
    const std::size_t next = header_.first_index + row * header_.decimate;
    block.first_index = next;
    if (next > last_ || block.channels.empty()) return 0;
    for (auto& col : block.columns) col.reserve(kRowsPerRead);
    const std::size_t after = read_rows(store_, run_id_, block.channels, next, last_,
                                        header_.decimate, kRowsPerRead, block.columns);
    return (after - next) / header_.decimate;
  }

 private:
  static constexpr std::size_t kRowsPerRead = 16384;
  db::Store& store_;
  std::int64_t run_id_;
  web::SampleSet header_;
  std::size_t last_;
};

}  // namespace

std::unique_ptr<web::SampleSource> LabService::open_samples(std::int64_t id,
                                                            const web::SampleQuery& q) {
  return api([&]() -> std::unique_ptr<web::SampleSource> {
    (void)store_.experiment(id);
    const auto run = last_run(id);
    if (!run) throw ApiError::conflict("experiment " + std::to_string(id) + " has not run yet");
    const auto available = store_.channels(run->id);
    std::vector<std::string> names = q.channels.empty() ? available : q.channels;
    for (const auto& n : names) {
      if (std::find(available.begin(), available.end(), n) == available.end()) {
        throw ApiError::bad_request("no channel '" + n + "' in this run", "channels");
      }
    }
    web::SampleSet header;
    header.period_s = period_of(*run);
    header.decimate = q.decimate;
    header.channels = names;
    std::size_t first = 0;
    std::size_t last = SIZE_MAX;
    if (q.t0_s) first = static_cast<std::size_t>(std::ceil(*q.t0_s / header.period_s - 1e-9));
    if (q.t1_s) last = static_cast<std::size_t>(std::floor(*q.t1_s / header.period_s + 1e-9));
    header.first_index = first;
    return std::make_unique<StoreSampleSource>(store_, run->id, std::move(header), last);
  });
}

web::SampleSet LabService::samples(std::int64_t id, const web::SampleQuery& q) {
  const auto source = open_samples(id, q);
  return api([&] {
    web::SampleSet s = source->header();
    s.columns.assign(s.channels.size(), {});
    web::SampleSet block;
    std::size_t row = 0;
    while (const std::size_t n = source->read(std::nullopt, row, block)) {
      for (std::size_t c = 0; c < s.columns.size(); ++c) {
        s.columns[c].insert(s.columns[c].end(), block.columns[c].begin(), block.columns[c].end());
      }
      row += n;
    }
    return s;
  });
}

std::shared_ptr<web::BodyStream> LabService::samples_hdf5(std::int64_t id,
                                                          const web::SampleQuery& q) {
  // The reader of the JSON and CSV downloads (a few stored windows a read), checking the query.
  const auto source = open_samples(id, q);
  return api([&]() -> std::shared_ptr<web::BodyStream> {
    const db::ExperimentRecord record = store_.experiment(id);
    const auto run = last_run(id);
    if (!run) throw ApiError::conflict("experiment " + std::to_string(id) + " has not run yet");
    Hdf5RunInfo info;
    info.experiment = experiment_json(record);
    info.profile_snapshot = run->info.profile_snapshot;
    info.exported_by = version_;
    try {  // the reference's unit and the gains' units, from the plan's controller
      const auto plan = plan_from_json(json::parse(record.plan_json));
      const Design design = design_controller(plan->controller, runner_.profile().plant);
      info.reference_unit = unit_in_brackets(design.reference);
      info.gain_units = gain_units(design.controller, design.gains);
    } catch (const std::exception&) {  // a plan that no longer fits the profile: units unknown
    }
    std::string name =
        (std::filesystem::temp_directory_path() / "jointrig-export-XXXXXX.h5").string();
    const int fd = ::mkstemps(name.data(), 3);
    if (fd < 0) throw std::runtime_error("HDF5 export: cannot create a temporary file");
    ::close(fd);
    const std::filesystem::path path(name);
    struct Remove {  // the name goes in any case: the stream below reads the open file
      std::filesystem::path p;
      ~Remove() {
        std::error_code ignored;
        std::filesystem::remove(p, ignored);
      }
    } remove{path};
    // Written a read's block at a time into the chunked, extendible datasets: memory holds one
    // block and one chunk per channel, whatever the run's length.
    const web::SampleSet& header = source->header();
    Hdf5SampleWriter writer(path, header.channels, header.period_s, header.first_index,
                            header.decimate, info);
    web::SampleSet block;
    std::vector<std::span<const double>> columns(header.channels.size());
    std::size_t row = 0;
    while (const std::size_t n = source->read(std::nullopt, row, block)) {
      for (std::size_t c = 0; c < columns.size(); ++c) columns[c] = block.columns[c];
      writer.append(columns);
      row += n;
    }
    writer.finish();
    const int in = ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
    if (in < 0) throw std::runtime_error(path.string() + ": cannot read the export back");
    return std::make_shared<web::FileBodyStream>(in);
  });
}

json::value LabService::metrics(std::int64_t id) {
  return api([&] {
    const json::object e = experiment_json(store_.experiment(id));
    if (e.at("metrics").is_null()) {
      throw ApiError::conflict("experiment " + std::to_string(id) + " has no metrics yet");
    }
    return e.at("metrics");
  });
}

json::value LabService::frf(std::int64_t id) {
  return api([&] {
    const db::ExperimentRecord e = store_.experiment(id);
    if (e.type != "backdrive" && e.type != "frf") {
      throw ApiError::conflict("a " + e.type + " experiment has no frequency response");
    }
    if (e.status != db::ExperimentStatus::completed) {
      throw ApiError::conflict("experiment " + std::to_string(id) + " is " +
                               std::string(db::to_string(e.status)));
    }
    web::SampleQuery q;
    q.channels = {"tau_d_Nm", "a_l_rad_s2"};
    const web::SampleSet s = samples(id, q);
    const std::vector<double>& x = s.columns[0];
    const std::vector<double>& y = s.columns[1];
    // An frf run is cut as its metrics are (the plan's start_s, segment and window); a
    // backdrive run, which has no such settings, by the record's length
    // (rt_core/experiment/frf.hpp).
    std::shared_ptr<const ExperimentPlan> plan;
    std::string plan_error;
    try {
      plan = plan_from_json(json::parse(e.plan_json));
    } catch (const std::exception& ex) {
      plan_error = ex.what();
    }
    const H1Spec spec = plan && plan->type == ExperimentType::frf ? plan->frf.h1() : H1Spec{};
    FrequencyResponse h;
    try {
      h = h1_estimate(x, y, 1.0 / s.period_s, spec);
    } catch (const std::invalid_argument&) {
      throw ApiError::conflict("the run is too short for a response");
    }
    // G_bf = a_l / tau_l^ext with tau_l^ext = -tau_d (rt_core/core/types.hpp).
    const RigProfile& profile = runner_.profile();
    std::vector<double> w;
    std::vector<std::complex<double>> g;
    json::array coh;
    for (std::size_t i = 0; i < h.h.size(); ++i) {  // h1_estimate has no DC bin
      const double f = h.frequency_hz[i];
      if (f < 1.0 || f > 300.0) continue;
      w.push_back(2.0 * std::numbers::pi * f);
      g.push_back(-h.h[i]);
      coh.emplace_back(h.coherence[i]);
    }
    AnalyticGbf analytic_curve;
    try {
      if (!plan) throw std::invalid_argument(plan_error);
      analytic_curve = analytic_gbf(*plan, profile, w);
    } catch (const std::exception& ex) {
      analytic_curve = {
          {}, std::string("none: the run's plan does not fit the daemon's profile: ") + ex.what()};
    }
    const std::vector<std::complex<double>>& model = analytic_curve.h;
    const std::vector<double> model_phase = analysis::unwrapped_phase_deg(model);
    json::array mag, phase, model_mag;
    for (std::size_t i = 0; i < w.size(); ++i) {
      mag.push_back(db_or_null(g[i]));
      // The measured phase on the 360 deg branch nearest the analytic curve's.
      const double p = std::arg(g[i]) * 180.0 / std::numbers::pi;
      phase.emplace_back(model.empty() ? p : p + 360.0 * std::round((model_phase[i] - p) / 360.0));
      if (!model.empty()) model_mag.push_back(db_or_null(model[i]));
    }
    json::value analytic = nullptr;
    if (!model.empty()) {
      analytic = {{"mag_db", std::move(model_mag)}, {"phase_deg", json::value_from(model_phase)}};
    }
    return json::value{{"input", "tau_l^ext = -tau_d [N m]"},
                       {"output", "a_l [rad/s^2]"},
                       {"w_rad_s", json::value_from(w)},
                       {"measured", {{"mag_db", mag}, {"phase_deg", phase}, {"coherence", coh}}},
                       {"analytic", std::move(analytic)},
                       {"analytic_model", analytic_curve.note},
                       {"ideal_mag_db", 20.0 * std::log10(1.0 / profile.plant.Jl_kgm2)}};
  });
}

json::value LabService::analysis(const std::string& kind, const json::object& params) {
  std::vector<std::string> kinds = analysis_kinds();
  kinds.insert(kinds.begin(), "design");
  if (std::find(kinds.begin(), kinds.end(), kind) == kinds.end()) {
    std::string known;
    for (const auto& k : kinds) known += (known.empty() ? "" : ", ") + k;
    throw ApiError::not_found("no analysis '" + kind + "' (known: " + known + ")");
  }
  try {
    const AnalysisRequest request = analysis_request(kind, params);
    const RigProfile profile = profile_of(params);
    if (kind != "design") return analyze(request, profile, kAnalysisLimits).document;
    try {
      return design_document(
          design_controller(profile_design(profile, request.controller), profile.plant), profile);
    } catch (const std::invalid_argument& e) {
      throw AnalysisError::of_design(e);
    }
  } catch (const AnalysisError& e) {
    throw ApiError::bad_request(e.what(), e.field());
  }
}

// The daemon's own profile, or a builtin one by name; never a path (the caller is a viewer).
RigProfile LabService::profile_of(const json::object& params) const {
  const auto* p = params.if_contains("profile");
  if (p == nullptr) return runner_.profile();
  if (!p->is_string()) throw AnalysisError("profile", "must be a profile name");
  const std::string name(p->as_string());
  if (name == runner_.profile().name) return runner_.profile();
  const auto builtin = builtin_profiles();
  if (std::find(builtin.begin(), builtin.end(), name) == builtin.end()) {
    std::string known = runner_.profile().name;
    for (const auto& b : builtin) {
      if (b != runner_.profile().name) known += ", " + b;
    }
    throw AnalysisError("profile", "unknown profile '" + name + "' (known: " + known + ")");
  }
  return load_profile(name);
}

json::value LabService::plan_schema() {
  return jointrig::plan_schema();
}

// The trip and the pause happen in memory before anything is written: a store that refuses
// writes (a full disk) is logged by the scheduler and changes neither the answer nor the state.
json::value LabService::estop(const std::string& who) {
  if (!runner_.estop()) {
    spdlog::error("e-stop by {}: latched, but the loop has not observed it within 100 ms", who);
  }
  after_estop(who);
  return health();
}

void LabService::after_estop(const std::string& who) {
  // In memory only: the scheduler's worker stores the pause right after the answer.
  scheduler_.pause_now("e-stop by " + who + ": an admin resets the rig, then the queue is resumed",
                       "estop");
  try {
    event("paused", std::nullopt);
  } catch (const std::exception& e) {
    spdlog::error("e-stop: cannot publish the paused queue: {}", e.what());
  }
}

json::value LabService::reset(const std::string& /*who*/) {
  return api([&] {
    runner_.reset();
    return health();
  });
}

json::value LabService::rig_check(const json::object& params, const std::string& who) {
  RigCheckOptions options;
  for (const auto& [key, value] : params) {
    double* field = nullptr;
    if (key == "pulse_fraction") {
      field = &options.pulse_fraction;
    } else if (key == "pulse_s") {
      field = &options.pulse_s;
    } else {
      throw ApiError::bad_request(
          std::string(key) + ": unknown field (known: pulse_fraction, pulse_s)", std::string(key));
    }
    if (!value.is_number()) {
      throw ApiError::bad_request(std::string(key) + ": must be a number", std::string(key));
    }
    *field = value.to_number<double>();
  }
  try {
    options.validate(runner_.profile().period_s);
  } catch (const FieldError& e) {
    throw ApiError::bad_request(e.what(), e.field());
  }
  if (scheduler_.current()) {
    throw ApiError::conflict("an experiment is running; check the rig between experiments");
  }
  return api([&]() -> json::value {
    try {
      spdlog::info("rig check by {}", who);
      return rig_check_json(runner_.rig_check(options));
    } catch (const FieldError& e) {
      throw ApiError::bad_request(e.what(), e.field());
    } catch (const db::Conflict&) {
      throw;  // api(): 409 with its message
    } catch (const std::runtime_error& e) {
      throw ApiError::conflict(std::string("the rig check could not run: ") + e.what());
    }
  });
}

json::value LabService::tokens() {
  if (!token_ops_.list) throw ApiError::not_found("token management is not available");
  return api([&] { return token_ops_.list(); });
}

json::value LabService::create_token(const std::string& name, const std::string& role) {
  if (!token_ops_.create) throw ApiError::not_found("token management is not available");
  return api([&] { return token_ops_.create(name, role); });
}

json::value LabService::revoke_token(const std::string& name) {
  if (!token_ops_.revoke) throw ApiError::not_found("token management is not available");
  return api([&] { return token_ops_.revoke(name); });
}

AcceptanceService& LabService::acceptance_service() const {
  if (acceptance_ == nullptr) throw ApiError::not_found("joints and acceptance are not wired");
  return *acceptance_;
}

json::value LabService::joints() {
  return acceptance_service().joints();
}

json::value LabService::create_joint(const json::object& body, const std::string& who) {
  return acceptance_service().create_joint(body, who);
}

json::value LabService::joint(const std::string& serial) {
  return acceptance_service().joint(serial);
}

json::value LabService::update_joint(const std::string& serial, const json::object& body,
                                     const std::string& who) {
  return acceptance_service().update_joint(serial, body, who);
}

json::value LabService::delete_joint(const std::string& serial, const std::string& who) {
  return acceptance_service().delete_joint(serial, who);
}

json::value LabService::calibrations(const std::string& serial) {
  return acceptance_service().calibrations(serial);
}

json::value LabService::add_calibration(const std::string& serial, const json::object& body,
                                        const std::string& who) {
  return acceptance_service().add_calibration(serial, body, who);
}

json::value LabService::joint_history(const std::string& serial,
                                      const std::vector<std::string>& golden) {
  return acceptance_service().history(serial, golden);
}

json::value LabService::recipes() {
  return acceptance_service().recipes();
}

json::value LabService::submit_acceptance(const json::object& body, const std::string& who) {
  json::object summary = acceptance_service().submit(body, who);
  event("submitted", summary.at("experiment_id").as_int64());
  if (publish_) {
    publish_(json_text(
        acceptance::acceptance_state_event(summary.at("id").as_int64(), "queued", nullptr)));
  }
  return summary;
}

json::value LabService::acceptances(const std::string& serial) {
  return acceptance_service().acceptances(serial);
}

json::value LabService::acceptance(std::int64_t id) {
  return acceptance_service().acceptance(id);
}

std::string LabService::acceptance_report(std::int64_t id) {
  return acceptance_service().report(id);
}

std::string LabService::acceptance_certificate(std::int64_t id) {
  return acceptance_service().certificate(id);
}

}  // namespace jointrig
