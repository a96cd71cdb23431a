#include "daemon/daemon_runner.hpp"

#include <spdlog/spdlog.h>

#include <chrono>
#include <cmath>
#include <thread>

#include "daemon/experiment_run.hpp"
#include "daemon/plan.hpp"
#include "daemon/run_records.hpp"
#include "db/errors.hpp"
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

// The tick of one run: everything it touches exists before the loop starts.
struct DaemonRunner::Session {
  SimRig& rig;
  ExperimentTick& tick;
  Recording& rec;
  std::uint64_t ticks;
  Supervisor& supervisor;
  TelemetryQueue* telemetry;
  LiveQueue& live;
  std::uint64_t live_every;
  std::uint64_t first_sample;  // index of this run's first sample within the experiment
  std::int64_t experiment;
  const std::atomic<bool>& abort;
  bool wait_for_recorder;  // fast mode: no deadline to keep, so wait rather than drop frames
  std::uint64_t k = 0;
  std::uint32_t ramp_left = 0;
  bool aborted = false;
  Sensors s;
  TickSample sample;
  TelemetryFrame frame;

  bool operator()(const TickInfo& info) noexcept {
    const RigStatus status = rig.read(s);
    const bool ok = supervisor.check(s, status, info.wake_ns, first_sample + k);
    Actuation a = tick.compute(s, k, sample);
    if (abort.load(std::memory_order_relaxed)) {
      a = Actuation{};
      aborted = true;
    }
    a = supervisor.limit(a);
    sample.command = a;
    (void)record_tick(rec, sample, &rig);
    if (telemetry != nullptr) {
      const std::span<const double> row = rec.next_row();  // the row just recorded
      frame.sample = first_sample + k;
      frame.count = static_cast<std::uint32_t>(std::min(row.size(), frame.values.size()));
      std::copy_n(row.begin(), frame.count, frame.values.begin());
      while (wait_for_recorder && telemetry->write_available() == 0) std::this_thread::yield();
      (void)telemetry->push(frame);
    }
    if (k % live_every == 0) {
      (void)live.push(LiveSample{experiment, first_sample + k, sample.t_s, s, a});
    }
    (void)rig.write(a);
    ++k;
    if (!ok || supervisor.tripped()) {
      // Keep ticking until the ramp to zero has been written, then end the run.
      if (ramp_left == 0) {
        const double ts = supervisor.params().period_s;
        ramp_left = static_cast<std::uint32_t>(
            std::max(1.0, std::ceil(supervisor.params().ramp_time_s / ts)));
      }
      return --ramp_left > 0;
    }
    return !aborted && k < ticks;
  }
};

DaemonRunner::DaemonRunner(Options options, SafetySignals& signals)
    : options_(std::move(options)),
      signals_(signals),
      supervisor_(SupervisorParams::for_limits(options_.profile.limits, options_.profile.period_s),
                  signals_),
      thread_([&] {
        LoopConfig c = options_.loop;
        c.period_s = options_.profile.period_s;
        return c;
      }()) {
  if (!(options_.live_rate_hz > 0.0)) throw std::invalid_argument("live_rate_hz must be positive");
  live_every_ = std::max<std::uint64_t>(
      1, static_cast<std::uint64_t>(
             std::floor(1.0 / (options_.live_rate_hz * options_.profile.period_s))));
}

void DaemonRunner::publish(const json::value& v) const {
  if (options_.publish) options_.publish(json_text(v));
}

bool DaemonRunner::tripped() const {
  const std::lock_guard lock(mutex_);
  return supervisor_.tripped() || signals_.estop.load();
}

json::object DaemonRunner::supervisor_json() const {
  const std::lock_guard lock(mutex_);
  json::object o;
  if (supervisor_.tripped()) {
    const TripRecord& t = supervisor_.trip();
    o = {{"state", "tripped"},
         {"reason", to_string(t.reason)},
         {"tick", t.tick},
         {"value", t.value},
         {"detail", nullptr}};
  } else if (signals_.estop.load()) {
    o = {{"state", "tripped"},
         {"reason", "estop"},
         {"tick", nullptr},
         {"value", 0.0},
         {"detail", "e-stop pressed while idle"}};
  } else {
    o = {{"state", "ok"},
         {"reason", nullptr},
         {"tick", nullptr},
         {"value", nullptr},
         {"detail", nullptr}};
  }
  return o;
}

json::object DaemonRunner::rig_json() const {
  json::object o{{"profile", profile_json(options_.profile)},
                 {"mode", options_.loop.paced ? "paced" : "fast"},
                 {"supervisor", supervisor_json()}};
  const TimingReport report = thread_.stats().report();
  const std::lock_guard lock(mutex_);
  o["running"] = running_;
  if (last_live_) {
    o["live"] = {{"experiment", last_live_->experiment},
                 {"t_s", last_live_->t_s},
                 {"sensors", sensors_json(last_live_->sensors)},
                 {"iq_ref_A", last_live_->command.iq_ref_A},
                 {"tau_d_cmd_Nm", last_live_->command.tau_d_cmd_Nm}};
  } else {
    o["live"] = nullptr;
  }
  o["timing"] = {{"since_start", timing_json(report.total)},
                 {"last_run", last_run_timing_ ? json::value(timing_json(*last_run_timing_))
                                               : json::value(nullptr)}};
  return o;
}

void DaemonRunner::estop() {
  signals_.estop.store(true);
  publish(json::object{{"type", "supervisor"}, {"state", "tripped"}, {"reason", "estop"}});
}

void DaemonRunner::reset() {
  const std::lock_guard lock(mutex_);
  if (running_) throw db::Conflict("an experiment is running; reset after it has ended");
  if (!supervisor_.tripped() && !signals_.estop.load()) throw db::Conflict("nothing is tripped");
  signals_.estop.store(false);
  supervisor_.reset();  // the tick is stopped: allowed from this thread
  signals_.trip_reason.store(TripReason::none);
  publish(json::object{{"type", "supervisor"}, {"state", "ok"}, {"reason", nullptr}});
}

RunSetup DaemonRunner::prepare(const db::ExperimentRecord& e) {
  if (tripped()) throw std::runtime_error("the rig is tripped: reset it before running");
  const auto plan = parse_plan(e.plan_json);
  check_plan(*plan, options_.profile);
  const SimConfig sim = sim_config_for(*plan, options_.profile);
  const Design design = design_controller(plan->controller, options_.profile.plant);
  json::object gains;
  for (const auto& [k, v] : design.gains) gains[k] = v;
  RunSetup setup;
  setup.run.gains_json = json_text(gains);
  setup.run.profile_snapshot = json_text(profile_json(options_.profile));
  setup.run.software_version = options_.software_version;
  setup.run.seed = sim.seed;
  const SimRig names(sim, options_.profile.period_s);
  setup.channels = recording_channels(&names);
  setup.period_s = options_.profile.period_s;
  return setup;
}

void DaemonRunner::publish_live(std::int64_t experiment) {
  std::vector<LiveSample> batch(live_.read_available());
  batch.resize(live_.pop(batch.data(), batch.size()));
  if (batch.empty()) return;
  {
    const std::lock_guard lock(mutex_);
    last_live_ = batch.back();
  }
  if (!options_.publish) return;
  json::array tau, wl, al, iq;
  for (const auto& b : batch) {
    tau.emplace_back(b.sensors.tau_s_Nm);
    wl.emplace_back(b.sensors.omega_l_rad_s);
    al.emplace_back(b.sensors.a_l_rad_s2);
    iq.emplace_back(b.sensors.iq_A);
  }
  publish(json::object{
      {"type", "telemetry"},
      {"t_s", batch.front().t_s},
      {"dt_s", static_cast<double>(live_every_) * options_.profile.period_s},
      {"experiment", experiment},
      {"channels", {{"tau_s_Nm", tau}, {"omega_l_rad_s", wl}, {"a_l_rad_s2", al}, {"iq_A", iq}}}});
}

ExperimentOutcome DaemonRunner::run(const db::ExperimentRecord& e, const RunContext& ctx) {
  const auto plan = parse_plan(e.plan_json);
  const RigProfile& profile = options_.profile;
  std::atomic<bool> abort{false};
  std::uint64_t next_sample = 0;
  {
    const std::lock_guard lock(mutex_);
    running_ = true;
  }
  publish(
      json::object{{"type", "queue"}, {"event", "started"}, {"id", e.id}, {"status", "running"}});
  thread_.stats().begin_run();

  const TickRunner on_rt_thread = [&](SimRig& rig, ExperimentTick& tick, Recording& rec,
                                      std::uint64_t ticks) {
    LoopOutcome out;
    if (supervisor_.tripped() || abort.load()) return out;  // later ke_sweep points: skip
    supervisor_.begin_run(plan->instability_trip);          // a new rig session, the plan's trips
    Session session{rig,   tick,        rec,         ticks, supervisor_, ctx.telemetry,
                    live_, live_every_, next_sample, e.id,  abort,       !options_.loop.paced,
                    0,     0,           false,       {},    {},          {}};
    for (const auto& w : thread_.start(session)) {
      if (std::find(warned_.begin(), warned_.end(), w) == warned_.end()) {
        spdlog::warn("real-time setup: {}", w);
        warned_.push_back(w);
      }
    }
    auto next_timing = std::chrono::steady_clock::now() + std::chrono::seconds(1);
    while (thread_.running()) {
      ctx.alive();
      if (ctx.stop.stop_requested()) abort.store(true);
      publish_live(e.id);
      if (std::chrono::steady_clock::now() >= next_timing) {
        next_timing += std::chrono::seconds(1);
        json::object t = timing_json(thread_.stats().report().run);
        t["type"] = "timing";
        t["experiment"] = e.id;
        publish(t);
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(20));
    }
    thread_.join();
    publish_live(e.id);
    next_sample += session.k;
    out.ticks = session.k;
    if (supervisor_.tripped()) {
      out.end = LoopOutcome::End::tripped;
      out.trip = supervisor_.trip();
    }
    return out;
  };

  ExperimentOutcome outcome;
  try {
    // The store gets every channel through the recorder; memory holds what the metrics need.
    const ExperimentResult result =
        run_experiment(*plan, profile, on_rt_thread, KeptChannels::metrics);
    outcome.metrics_json = json_text(result_document(*plan, profile, result));
    if (supervisor_.tripped()) {
      outcome.kind = ExperimentOutcome::Kind::tripped;
      outcome.trip = trip_record(supervisor_.trip());
      outcome.message = to_string(supervisor_.trip().reason);
    } else if (abort.load()) {
      outcome.kind = ExperimentOutcome::Kind::cancelled;
      outcome.message = "aborted";
    } else if (result.failed) {
      outcome.kind = ExperimentOutcome::Kind::failed;
      const auto* end = result.metrics.if_contains("end");
      outcome.message = end != nullptr && end->is_string() ? std::string(end->as_string())
                                                           : "the run ended early";
    }
  } catch (...) {
    const std::lock_guard lock(mutex_);
    running_ = false;
    throw;
  }
  const TimingSummary timing = thread_.stats().report().run;
  outcome.timing = timing_record(timing);
  {
    const std::lock_guard lock(mutex_);
    running_ = false;
    last_run_timing_ = timing;
  }
  if (outcome.kind == ExperimentOutcome::Kind::tripped) {
    publish(json::object{{"type", "supervisor"},
                         {"state", "tripped"},
                         {"reason", outcome.message},
                         {"tick", supervisor_.trip().tick}});
  }
  static constexpr const char* kKinds[] = {"completed", "failed", "tripped", "cancelled"};
  publish(json::object{{"type", "queue"},
                       {"event", "finished"},
                       {"id", e.id},
                       {"status", kKinds[static_cast<int>(outcome.kind)]}});
  return outcome;
}

}  // namespace jointrig
