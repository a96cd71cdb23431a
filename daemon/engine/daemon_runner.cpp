#include "daemon/engine/daemon_runner.hpp"

#include <spdlog/spdlog.h>
#include <time.h>

#include <chrono>
#include <cmath>
#include <thread>

#include "daemon/engine/experiment_run.hpp"
#include "daemon/plan/plan.hpp"
#include "daemon/results/run_records.hpp"
#include "db/errors.hpp"
#include "rigs/can/can_rig.hpp"
#include "rigs/rig_factory.hpp"
#include "web/json_text.hpp"

namespace jointrig {

namespace json = boost::json;

namespace {

json::object timing_json(const TimingSummary& t) {
  return jointrig::timing_json(timing_record(t));
}

json::object sensors_json(const Sensors& s) {
  return {{"theta_m_rad", s.theta_m_rad},
          {"omega_m_rad_s", s.omega_m_rad_s},
          {"iq_A", s.iq_A},
          {"tau_s_Nm", s.tau_s_Nm},
          {"a_l_rad_s2", s.a_l_rad_s2},
          {"theta_l_rad", s.theta_l_rad},
          {"omega_l_rad_s", s.omega_l_rad_s},
          {"tau_d_Nm", s.tau_d_Nm}};
}

}  // namespace

json::object profile_json(const RigProfile& p) {
  const PlantParams& k = p.plant;
  const Limits& l = p.limits;
  return {{"name", p.name},
          {"description", p.description},
          {"source", p.source},
          {"period_s", p.period_s},
          {"plant",
           {{"Kt_Nm_A", k.Kt_Nm_A},
            {"Jm_kgm2", k.Jm_kgm2},
            {"Dm_Nms_rad", k.Dm_Nms_rad},
            {"Jl_kgm2", k.Jl_kgm2},
            {"Ks_Nm_rad", k.Ks_Nm_rad},
            {"Rg", k.Rg},
            {"Ke_Nm_rad", k.Ke_Nm_rad},
            {"g_trq_rad_s", k.g_trq_rad_s},
            {"g_acc_rad_s", k.g_acc_rad_s}}},
          {"limits",
           {{"current_A", l.current_A},
            {"torsion_torque_Nm", l.torsion_torque_Nm},
            {"load_velocity_rad_s", l.load_velocity_rad_s},
            {"load_angle_min_rad", l.load_angle_min_rad},
            {"load_angle_max_rad", l.load_angle_max_rad},
            {"disturbance_torque_Nm", l.disturbance_torque_Nm}}}};
}

// The loop's sink: telemetry frames for the recorder during a run, decimated live samples
// always. Runs on the loop's thread.
class DaemonRunner::Sink final : public TickSink {
 public:
  Sink(LiveQueue& live, std::uint64_t live_every) : live_(live), live_every_(live_every) {}

  /// The recorder's queue of the run in progress (null: not recorded). Set by the control
  /// thread before it submits a run, cleared after the run has come back.
  std::atomic<TelemetryQueue*> telemetry{nullptr};

  bool emit(const TickSample& x, std::span<const double> row,
            const PreparedRun* run) noexcept override {
    if (run == nullptr) {
      if (++idle_ticks_ % live_every_ == 0) {
        (void)live_.push(LiveSample{0, x.tick, 0.0, x.sensors, x.command});
      }
      return true;
    }
    bool kept = true;
    if (TelemetryQueue* q = telemetry.load(std::memory_order_acquire); q != nullptr) {
      frame_.sample = x.tick;
      frame_.count = static_cast<std::uint32_t>(std::min(row.size(), frame_.values.size()));
      std::copy_n(row.begin(), frame_.count, frame_.values.begin());
      kept = q->push(frame_);
    }
    if (x.tick % live_every_ == 0) {
      (void)live_.push(LiveSample{run->tag, x.tick, x.t_s, x.sensors, x.command});
    }
    return kept;
  }

  // Fast mode: no deadline to keep, so the tick sleeps until the recorder has made room rather
  // than dropping a frame.
  void wait_for_room(const std::atomic<bool>& abort) noexcept override {
    TelemetryQueue* q = telemetry.load(std::memory_order_acquire);
    if (q == nullptr) return;
    const timespec pause{0, 100'000};
    while (q->write_available() == 0 && !abort.load(std::memory_order_acquire)) {
      nanosleep(&pause, nullptr);
    }
  }

 private:
  LiveQueue& live_;
  std::uint64_t live_every_;
  std::uint64_t idle_ticks_ = 0;
  TelemetryFrame frame_;
};

namespace {

// Runs each prepared run on the daemon's loop and waits for it, beating the scheduler's
// heartbeat and turning a stop request into the run's abort.
class LoopExecutor final : public RunExecutor {
 public:
  LoopExecutor(const Rig& rig, RtLoop& loop, const RunContext& context)
      : rig_(rig), loop_(loop), context_(context) {}

  [[nodiscard]] const Rig& rig() const override { return rig_; }

  void execute(PreparedRun& run) override {
    if (context_.stop.stop_requested()) run.abort.store(true);
    if (!loop_.submit(&run)) throw std::logic_error("the real-time loop has a run pending");
    for (;;) {
      if (PreparedRun* done = loop_.take_finished(); done == &run) return;
      context_.alive();
      // Stopped, or the store cannot keep the samples (the run fails whatever it returns):
      // the loop ends the run at its next tick and ramps to zero.
      if (context_.stop.stop_requested() ||
          (context_.unstored_samples != nullptr && context_.unstored_samples->load() > 0)) {
        run.abort.store(true);
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(5));
    }
  }

 private:
  const Rig& rig_;
  RtLoop& loop_;
  const RunContext& context_;
};

const char* state_name(RtLoop::State s) {
  switch (s) {
    case RtLoop::State::idle:
      return "idle";
    case RtLoop::State::running:
      return "running";
    case RtLoop::State::tripped:
      return "tripped";
    case RtLoop::State::parked:
      return "parked";
  }
  return "unknown";
}

}  // namespace

DaemonRunner::DaemonRunner(Options options, SafetySignals& signals)
    : options_(std::move(options)), signals_(signals) {
  if (!(options_.live_rate_hz > 0.0)) throw std::invalid_argument("live_rate_hz must be positive");
  rig_ = make_rig(options_.profile, options_.rig);
  rig_->configure();
  const double ts = rig_->period_s();
  SupervisorParams sp = SupervisorParams::for_limits(options_.profile.limits, ts);
  sp.watchdog_timeout_s = options_.watchdog_timeout_s;
  supervisor_ = std::make_unique<Supervisor>(sp, signals_);
  live_every_ = std::max<std::uint64_t>(
      1, static_cast<std::uint64_t>(std::floor(1.0 / (options_.live_rate_hz * ts))));
  sink_ = std::make_unique<Sink>(live_, live_every_);
  LoopConfig config = options_.loop;
  config.period_s = ts;
  loop_ = std::make_unique<RtLoop>(*rig_, *supervisor_, sink_.get(), !config.paced);
  // The loop's thread and its real-time setup first, the rig's enabling after, so that the
  // first tick follows the enabling within a period (RtLoop::start_parked()).
  loop_->start_parked();
  thread_ = std::make_unique<RtThread>(config);
  const std::vector<std::string> warnings = thread_->start(*loop_);
  const auto stop_loop = [this] {
    loop_->request_stop();
    thread_->join();
    rig_->deactivate();
  };
  if (!warnings.empty() && options_.rt_setup == RtSetup::enforce) {
    stop_loop();
    std::string all;
    for (const auto& w : warnings) all += (all.empty() ? "" : "; ") + w;
    throw std::runtime_error("real-time setup failed and realtime.setup is \"enforce\": " + all);
  }
  for (const auto& w : warnings) spdlog::warn("real-time setup: {}", w);
  {
    // Until the loop has the rig again: the enabling's last heartbeat and the loop's first one
    // must not be further apart than the drives' consumer time.
    const auto rt = control_priority();
    try {
      rig_->activate();
    } catch (...) {
      stop_loop();
      throw;
    }
    loop_->unpark();
  }
  for (int i = 0; i < 1000 && loop_->state() == RtLoop::State::parked; ++i) {
    std::this_thread::sleep_for(std::chrono::milliseconds(1));
  }
  spdlog::info("rig {}: active, the loop ticks every {} s ({})", rig_->name(), ts,
               config.paced ? "paced" : "fast runs, paced idle");
  service_ = std::thread([this] { service(); });
}

DaemonRunner::~DaemonRunner() {
  stopping_.store(true);
  if (service_.joinable()) service_.join();
  loop_->request_stop();
  thread_->join();
  rig_->deactivate();
}

std::optional<ScopedRealtimePriority> DaemonRunner::control_priority() const {
  if (!options_.loop.paced) return std::nullopt;  // fast mode: a simulated rig, no deadline
  return std::make_optional<ScopedRealtimePriority>(std::max(1, options_.loop.priority - 2));
}

void DaemonRunner::publish(const json::value& v) const {
  if (options_.publish) options_.publish(json_text(v));
}

bool DaemonRunner::tripped() const {
  return signals_.trip_reason.load(std::memory_order_acquire) != TripReason::none ||
         signals_.estop.load(std::memory_order_acquire);
}

json::object DaemonRunner::supervisor_json() const {
  const TripRecord t = signals_.trip();
  if (t.reason != TripReason::none) {
    return {{"state", "tripped"},
            {"reason", to_string(t.reason)},
            {"tick", t.tick},
            {"value", t.value},
            {"detail", nullptr}};
  }
  if (signals_.estop.load(std::memory_order_acquire)) {
    // Pressed, and not yet latched: the loop trips at its next tick.
    return {{"state", "tripped"},
            {"reason", "estop"},
            {"tick", nullptr},
            {"value", 0.0},
            {"detail", "e-stop pressed; the loop latches it at its next tick"}};
  }
  return {{"state", "ok"},
          {"reason", nullptr},
          {"tick", nullptr},
          {"value", nullptr},
          {"detail", nullptr}};
}

json::object DaemonRunner::rig_json() const {
  json::object o{{"profile", profile_json(options_.profile)},
                 {"mode", options_.loop.paced ? "paced" : "fast"},
                 {"supervisor", supervisor_json()}};
  const TimingReport report = thread_->stats().report();
  o["running"] = running_experiment_.load() != 0;
  o["loop"] = {{"rig", rig_->name()},
               {"state", state_name(loop_->state())},
               {"ticks", loop_->ticks()},
               {"deactivations", loop_->deactivations()}};
  const std::lock_guard lock(mutex_);
  if (last_live_) {
    o["live"] = {{"experiment", last_live_->experiment == 0 ? json::value(nullptr)
                                                            : json::value(last_live_->experiment)},
                 {"t_s", last_live_->t_s},
                 {"sensors", sensors_json(last_live_->sensors)},
                 {"iq_ref_A", last_live_->command.iq_ref_A},
                 {"tau_d_cmd_Nm", last_live_->command.tau_d_cmd_Nm}};
  } else {
    o["live"] = nullptr;
  }
  json::object since_start = timing_json(report.total);
  if (RigBusHealth now; rig_->bus_health(now)) {
    since_start["rig_health"] = rig_health_since_start_json(now);
  }
  json::value last_run = nullptr;
  if (last_run_timing_) {
    db::TimingRecord t = timing_record(*last_run_timing_);
    t.rig_health = last_run_rig_health_;
    last_run = timing_json(t);
  }
  o["timing"] = {{"since_start", std::move(since_start)}, {"last_run", std::move(last_run)}};
  return o;
}

std::optional<TripRecord> DaemonRunner::estop(std::chrono::microseconds observe_bound) {
  signals_.estop.store(true, std::memory_order_release);
  // The tick latches it within one period (125 us on the simulated rig): poll finely.
  const auto deadline = std::chrono::steady_clock::now() + observe_bound;
  std::optional<TripRecord> trip;
  for (;;) {
    const TripRecord t = signals_.trip();
    if (t.reason != TripReason::none) {
      trip = t;
      break;
    }
    if (std::chrono::steady_clock::now() >= deadline) break;
    std::this_thread::sleep_for(std::chrono::microseconds(20));
  }
  publish(json::object{{"type", "supervisor"}, {"state", "tripped"}, {"reason", "estop"}});
  return trip;
}

void DaemonRunner::reset() {
  if (running_experiment_.load() != 0 || loop_->state() == RtLoop::State::running) {
    throw db::Conflict("an experiment is running; reset after it has ended");
  }
  if (!tripped()) throw db::Conflict("nothing is tripped");
  signals_.estop.store(false, std::memory_order_release);
  // The loop stops touching the rig while it is brought up again on this thread.
  if (!loop_->park(1.0)) throw std::runtime_error("the real-time loop does not answer");
  {
    const auto rt = control_priority();  // until the loop has the rig again
    try {
      rig_->activate();
    } catch (...) {
      loop_->unpark();
      throw;
    }
    loop_->rearm();
  }
  for (int i = 0; i < 200 && (loop_->state() == RtLoop::State::parked ||
                              signals_.trip_reason.load() != TripReason::none);
       ++i) {
    std::this_thread::sleep_for(std::chrono::milliseconds(1));
  }
  publish(json::object{{"type", "supervisor"}, {"state", "ok"}, {"reason", nullptr}});
}

RigCheckReport DaemonRunner::rig_check(const RigCheckOptions& options) {
  auto* can = dynamic_cast<CanRig*>(rig_.get());
  if (can == nullptr) {
    throw db::Conflict("the rig check is for CAN rigs; this daemon runs the " +
                       std::string(rig_->name()) + " rig");
  }
  bool idle = false;
  if (!checking_.compare_exchange_strong(idle, true)) throw db::Conflict("a rig check is running");
  struct Clear {
    std::atomic<bool>& flag;
    ~Clear() { flag.store(false); }
  } clear{checking_};
  // With run(): checking_ is set before running_experiment_ is read, running_experiment_ before
  // checking_ (sequentially consistent), so at most one of the two goes on.
  if (running_experiment_.load() != 0 || loop_->state() == RtLoop::State::running) {
    throw db::Conflict("an experiment is running; check the rig between experiments");
  }
  if (tripped()) throw db::Conflict("the rig is tripped: reset it before the check");
  RigCheck check(*can, options_.profile, options);
  check.begin_heartbeats();
  spdlog::info("rig check: identity and firmware (loop parked)");
  if (!loop_->park(1.0)) throw std::runtime_error("the real-time loop does not answer");
  {
    const auto rt = control_priority();  // until the loop has the rig again
    try {
      check.identify();
    } catch (...) {
      loop_->unpark();
      throw;
    }
    loop_->unpark();
  }
  Recording recording = check.make_recording();
  auto run = check.pulse_run(recording);
  spdlog::info("rig check: current pulse of +-{} A for {} ms each way", check.report().pulse_iq_A,
               options.pulse_s * 1e3);
  if (!loop_->submit(run.get())) throw std::logic_error("the real-time loop has a run pending");
  while (loop_->take_finished() != run.get()) {
    signals_.heartbeat.fetch_add(1, std::memory_order_release);  // this thread is alive
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  check.analyze(*run, recording);
  while (check.heartbeat_time_left() > 0.0) {
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  check.end_heartbeats();
  const RigCheckReport& report = check.report();
  spdlog::info("rig check: {}", report.passed() ? "passed" : "FAILED");
  if (run->outcome.end == LoopOutcome::End::tripped) {
    publish(json::object{{"type", "supervisor"},
                         {"state", "tripped"},
                         {"reason", to_string(run->outcome.trip.reason)},
                         {"tick", run->outcome.trip.tick}});
  }
  return report;
}

RunSetup DaemonRunner::prepare(const db::ExperimentRecord& e) {
  if (tripped()) throw std::runtime_error("the rig is tripped: reset it before running");
  const auto plan = for_profile(parse_plan(e.plan_json), options_.profile);
  check_plan(*plan, options_.profile);
  const Design design = design_controller(plan->controller, options_.profile.plant);
  json::object gains;
  for (const auto& [k, v] : design.gains) gains[k] = v;
  RunSetup setup;
  setup.run.gains_json = json_text(gains);
  setup.run.profile_snapshot = json_text(profile_json(options_.profile));
  setup.run.software_version = options_.software_version;
  try {
    const auto state = rig_->prepare_run(run_settings(*plan, nullptr));
    setup.run.seed = state != nullptr ? state->seed() : 0;
  } catch (const std::invalid_argument& err) {
    rethrow_field_error(err);
  }
  setup.channels = recording_channels(rig_->channels());
  setup.period_s = rig_->period_s();
  const auto ticks = static_cast<std::uint64_t>(std::llround(plan->duration_s / setup.period_s));
  setup.expected_samples = ticks * std::max<std::size_t>(1, plan->points.size());
  return setup;
}

void DaemonRunner::drain_live() {
  std::vector<LiveSample> batch(live_.read_available());
  batch.resize(live_.pop(batch.data(), batch.size()));
  if (batch.empty()) return;
  {
    const std::lock_guard lock(mutex_);
    last_live_ = batch.back();
  }
  if (!options_.publish) return;
  // The stream carries the experiments' samples; idle ones only update the rig page.
  json::array tau, wl, al, iq;
  std::int64_t experiment = 0;
  double t0 = 0.0;
  for (const auto& b : batch) {
    if (b.experiment == 0) continue;
    if (experiment == 0) {
      experiment = b.experiment;
      t0 = b.t_s;
    }
    tau.emplace_back(b.sensors.tau_s_Nm);
    wl.emplace_back(b.sensors.omega_l_rad_s);
    al.emplace_back(b.sensors.a_l_rad_s2);
    iq.emplace_back(b.sensors.iq_A);
  }
  if (experiment == 0) return;
  publish(json::object{
      {"type", "telemetry"},
      {"t_s", t0},
      {"dt_s", static_cast<double>(live_every_) * rig_->period_s()},
      {"experiment", experiment},
      {"channels", {{"tau_s_Nm", tau}, {"omega_l_rad_s", wl}, {"a_l_rad_s2", al}, {"iq_A", iq}}}});
}

void DaemonRunner::service() {
  auto next_timing = std::chrono::steady_clock::now() + std::chrono::seconds(1);
  while (!stopping_.load()) {
    try {
      drain_live();
      if (std::chrono::steady_clock::now() >= next_timing) {
        next_timing += std::chrono::seconds(1);
        if (const std::int64_t id = running_experiment_.load(); id != 0) {
          json::object t = timing_json(thread_->stats().report().run);
          t["type"] = "timing";
          t["experiment"] = id;
          t["progress"] = progress_json(id);
          publish(t);
        }
      }
    } catch (const std::exception& e) {
      spdlog::error("live stream: {}", e.what());
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
}

json::value DaemonRunner::progress_json(std::int64_t experiment) const {
  // Read off the loop's telemetry (the live samples the service thread drains), never the tick.
  std::uint64_t tick = 0;
  {
    const std::lock_guard lock(mutex_);
    if (!last_live_ || last_live_->experiment != experiment) return nullptr;
    tick = last_live_->tick;
  }
  const std::uint64_t per_point = run_ticks_per_point_.load();
  const std::uint64_t points = std::max<std::uint64_t>(1, run_points_.load());
  if (per_point == 0) return nullptr;
  const std::uint64_t total = per_point * points;
  tick = std::min(tick + 1, total);  // samples done
  const double ts = rig_->period_s();
  const std::uint64_t point = std::min(points, tick / per_point + 1);
  return json::object{{"tick", tick},
                      {"ticks", total},
                      {"point", point},
                      {"points", points},
                      {"elapsed_s", static_cast<double>(tick) * ts},
                      {"duration_s", static_cast<double>(total) * ts},
                      {"remaining_s", static_cast<double>(total - tick) * ts}};
}

DaemonRunner::BusWindow DaemonRunner::begin_bus_window() {
  // Off the tick (the rig's relaxed atomics), in the same window as the run's timing.
  BusWindow w;
  w.has_bus = rig_->bus_health(w.start);
  if (w.has_bus) rig_->reset_bus_health_peaks();
  return w;
}

std::optional<db::RigHealthRecord> DaemonRunner::end_bus_window(const BusWindow& w) const {
  RigBusHealth end;
  if (!w.has_bus || !rig_->bus_health(end)) return std::nullopt;
  return rig_health_record(w.start, end);
}

ExperimentOutcome DaemonRunner::run(const db::ExperimentRecord& e, const RunContext& ctx) {
  const auto plan = for_profile(parse_plan(e.plan_json), options_.profile);
  const RigProfile& profile = options_.profile;
  run_ticks_per_point_.store(
      static_cast<std::uint64_t>(std::llround(plan->duration_s / rig_->period_s())));
  run_points_.store(std::max<std::size_t>(1, plan->points.size()));
  running_experiment_.store(e.id);
  // A rig check that began before this experiment ends first (rig_check(): its pulse is short).
  while (checking_.load()) {
    ctx.alive();
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  sink_->telemetry.store(ctx.telemetry, std::memory_order_release);
  publish(
      json::object{{"type", "queue"}, {"event", "started"}, {"id", e.id}, {"status", "running"}});
  thread_->stats().begin_run();
  const BusWindow bus = begin_bus_window();
  spdlog::info("experiment {} ({}, {}): started", e.id, to_string(plan->type),
               plan->controller.type);

  ExperimentOutcome outcome;
  json::object doc;
  std::uint64_t experiment_ticks = 0;
  try {
    LoopExecutor executor(*rig_, *loop_, ctx);
    // The store gets every channel through the recorder; memory holds what the metrics need.
    const ExperimentResult result =
        run_experiment(*plan, profile, executor, KeptChannels::metrics, e.id);
    doc = result_document(*plan, profile, result);
    std::uint64_t lost = 0;
    std::uint64_t ticks = 0;
    std::optional<TripRecord> trip;
    bool aborted = false;
    for (const auto& r : result.runs) {
      lost += r.outcome.lost_samples;
      ticks += r.outcome.ticks;
      experiment_ticks += r.outcome.ticks;
      if (r.outcome.end == LoopOutcome::End::tripped && !trip) trip = r.outcome.trip;
      aborted = aborted || r.outcome.end == LoopOutcome::End::aborted;
    }
    json::array& reasons = doc["verdict"].as_object()["reasons"].as_array();
    if (lost > 0) {
      reasons.emplace_back(std::to_string(lost) + " of " + std::to_string(ticks) +
                           " samples were lost: the recorder's queue was full");
    }
    doc["verdict"].as_object()["passed"] = reasons.empty();
    doc["failed"] = !reasons.empty();
    if (trip) {
      outcome.kind = ExperimentOutcome::Kind::tripped;
      outcome.trip = trip_record(*trip);
      outcome.message = to_string(trip->reason);
    } else if (aborted) {
      outcome.kind = ExperimentOutcome::Kind::cancelled;
      outcome.message = "aborted";
    } else if (!reasons.empty()) {
      // The verdict's reasons, the same as `jointrig run` prints: an unstable point, a failed
      // expectation, an early end, lost samples.
      outcome.kind = ExperimentOutcome::Kind::failed;
      for (const auto& r : reasons) {
        if (!outcome.message.empty()) outcome.message += "; ";
        outcome.message += std::string(r.as_string());
      }
    }
  } catch (...) {
    sink_->telemetry.store(nullptr, std::memory_order_release);
    running_experiment_.store(0);
    throw;
  }
  sink_->telemetry.store(nullptr, std::memory_order_release);
  // The timing window runs from begin_run() to here: the experiment's ticks and the few idle
  // ticks around them; its tick count is the experiment's.
  TimingSummary timing = thread_->stats().report().run;
  timing.ticks = experiment_ticks;
  outcome.timing = timing_record(timing);
  outcome.timing->rig_health = end_bus_window(bus);
  if (!doc.empty()) {
    // Fast mode has no deadlines: its latencies say nothing about the rig.
    if (auto w = options_.loop.paced ? timing_warning(timing, profile.timing) : std::nullopt) {
      spdlog::warn("experiment {}: {}", e.id, w->at("message").as_string().c_str());
      doc["warnings"].as_array().push_back(std::move(*w));
    }
    // Lost or late feedback, or a bus that left error-active, is not a clean pass (a warning: what
    // it did to the loop, the supervisor trips on).
    if (auto w = outcome.timing->rig_health ? rig_health_warning(*outcome.timing->rig_health)
                                            : std::nullopt) {
      spdlog::warn("experiment {}: {}", e.id, w->at("message").as_string().c_str());
      doc["warnings"].as_array().push_back(std::move(*w));
    }
    outcome.metrics_json = json_text(doc);
  }
  {
    const std::lock_guard lock(mutex_);
    last_run_timing_ = timing;
    last_run_rig_health_ = outcome.timing->rig_health;
  }
  running_experiment_.store(0);
  static constexpr const char* kKinds[] = {"completed", "failed", "tripped", "cancelled"};
  const char* kind = kKinds[static_cast<int>(outcome.kind)];
  if (outcome.kind == ExperimentOutcome::Kind::tripped) {
    spdlog::warn("experiment {}: tripped ({}) at tick {}, value {}", e.id, outcome.message,
                 outcome.trip->tick, outcome.trip->value);
    publish(json::object{{"type", "supervisor"},
                         {"state", "tripped"},
                         {"reason", outcome.message},
                         {"tick", outcome.trip->tick}});
  }
  spdlog::info("experiment {}: {}{}{}", e.id, kind, outcome.message.empty() ? "" : ": ",
               outcome.message);
  publish(json::object{{"type", "queue"}, {"event", "finished"}, {"id", e.id}, {"status", kind}});
  return outcome;
}

RunSetup DaemonRunner::job_setup() const {
  if (tripped()) throw std::runtime_error("the rig is tripped: reset it before running");
  RunSetup setup;
  setup.run.gains_json = "{}";
  setup.run.profile_snapshot = json_text(profile_json(options_.profile));
  setup.run.software_version = options_.software_version;
  setup.channels = recording_channels(rig_->channels());
  setup.period_s = rig_->period_s();
  return setup;
}

ExperimentOutcome DaemonRunner::run_job(const db::ExperimentRecord& e, const RunContext& ctx,
                                        const Job& job) {
  run_ticks_per_point_.store(0);  // no progress known ahead
  run_points_.store(1);
  running_experiment_.store(e.id);
  publish(
      json::object{{"type", "queue"}, {"event", "started"}, {"id", e.id}, {"status", "running"}});
  thread_->stats().begin_run();
  const BusWindow bus = begin_bus_window();
  spdlog::info("experiment {} ({}): started", e.id, e.type);
  ExperimentOutcome outcome;
  try {
    LoopExecutor executor(*rig_, *loop_, ctx);
    outcome = job(executor);
  } catch (...) {
    running_experiment_.store(0);
    throw;
  }
  const TimingSummary timing = thread_->stats().report().run;
  outcome.timing = timing_record(timing);
  outcome.timing->rig_health = end_bus_window(bus);
  {
    const std::lock_guard lock(mutex_);
    last_run_timing_ = timing;
    last_run_rig_health_ = outcome.timing->rig_health;
  }
  running_experiment_.store(0);
  static constexpr const char* kKinds[] = {"completed", "failed", "tripped", "cancelled"};
  const char* kind = kKinds[static_cast<int>(outcome.kind)];
  if (outcome.kind == ExperimentOutcome::Kind::tripped && outcome.trip) {
    spdlog::warn("experiment {}: tripped ({}) at tick {}, value {}", e.id, outcome.trip->reason,
                 outcome.trip->tick, outcome.trip->value);
    publish(json::object{{"type", "supervisor"},
                         {"state", "tripped"},
                         {"reason", outcome.trip->reason},
                         {"tick", outcome.trip->tick}});
  }
  spdlog::info("experiment {}: {}{}{}", e.id, kind, outcome.message.empty() ? "" : ": ",
               outcome.message);
  publish(json::object{{"type", "queue"}, {"event", "finished"}, {"id", e.id}, {"status", kind}});
  return outcome;
}

}  // namespace jointrig
