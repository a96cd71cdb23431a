#include "daemon/scheduler.hpp"

#include <spdlog/spdlog.h>

#include <algorithm>
#include <chrono>

namespace jointrig {

namespace {

using db::Conflict;
using db::ExperimentStatus;

constexpr const char* kPausedKey = "queue.paused";

std::string name(std::int64_t id) {
  return "experiment " + std::to_string(id);
}

ExperimentStatus final_status(ExperimentOutcome::Kind kind) {
  switch (kind) {
    case ExperimentOutcome::Kind::completed:
      return ExperimentStatus::completed;
    case ExperimentOutcome::Kind::failed:
      return ExperimentStatus::failed;
    case ExperimentOutcome::Kind::tripped:
      return ExperimentStatus::tripped;
    case ExperimentOutcome::Kind::cancelled:
      return ExperimentStatus::cancelled;
  }
  return ExperimentStatus::failed;
}

ExperimentOutcome failure(const std::string& message) {
  ExperimentOutcome o;
  o.kind = ExperimentOutcome::Kind::failed;
  o.message = message;
  return o;
}

}  // namespace

Scheduler::Scheduler(db::Store& store, ExperimentRunner& runner, Recorder* recorder,
                     std::atomic<std::uint64_t>* heartbeat)
    : store_(store), runner_(runner), recorder_(recorder), heartbeat_(heartbeat) {
  recovered_ = store_.interrupt_running("the daemon stopped while it ran; partial samples kept");
  for (const auto id : recovered_) {
    store_.log_event("recovery", name(id) + " was running at startup: interrupted", id);
  }
}

Scheduler::~Scheduler() {
  stop();
}

void Scheduler::beat() {
  if (heartbeat_ != nullptr) heartbeat_->fetch_add(1, std::memory_order_release);
}

std::int64_t Scheduler::submit(const std::string& type, const std::string& plan_json,
                               const std::string& submitted_by) {
  const std::int64_t id = store_.add_experiment({type, plan_json, submitted_by, {}});
  wake_.notify_all();
  return id;
}

void Scheduler::cancel(std::int64_t id) {
  const std::lock_guard lock(mutex_);
  const db::ExperimentRecord e = store_.experiment(id);
  if (e.status == ExperimentStatus::running) {
    throw Conflict(name(id) + " is running: abort it instead of cancelling");
  }
  if (e.status != ExperimentStatus::queued ||
      !store_.transition(id, ExperimentStatus::queued, ExperimentStatus::cancelled,
                         "cancelled by operator")) {
    throw Conflict(name(id) + " is " + std::string(db::to_string(e.status)) +
                   ": only a queued experiment can be cancelled");
  }
}

void Scheduler::abort(std::int64_t id) {
  const std::lock_guard lock(mutex_);
  const db::ExperimentRecord e = store_.experiment(id);
  if (e.status != ExperimentStatus::running || current_ != id ||
      !store_.transition(id, ExperimentStatus::running, ExperimentStatus::cancelled,
                         "aborted by operator")) {
    throw Conflict(name(id) + " is " + std::string(db::to_string(e.status)) +
                   ": only the running experiment can be aborted");
  }
  stop_source_.request_stop();
}

void Scheduler::move(std::int64_t id, std::size_t position) {
  const std::lock_guard lock(mutex_);
  const db::ExperimentRecord e = store_.experiment(id);
  if (e.status != ExperimentStatus::queued) {
    throw Conflict(name(id) + " is " + std::string(db::to_string(e.status)) +
                   ": only a queued experiment can be moved");
  }
  std::vector<std::int64_t> order;
  for (const auto& q : store_.queue()) {
    if (q.id != id) order.push_back(q.id);
  }
  if (position > order.size()) {
    throw std::invalid_argument("position must be between 0 and " + std::to_string(order.size()) +
                                " (got " + std::to_string(position) + ")");
  }
  order.insert(order.begin() + static_cast<std::ptrdiff_t>(position), id);
  store_.reorder_queue(order);
  wake_.notify_all();
}

std::int64_t Scheduler::rerun(std::int64_t id, const std::string& submitted_by) {
  const db::ExperimentRecord e = store_.experiment(id);
  if (!db::is_final(e.status)) {
    throw Conflict(name(id) + " is " + std::string(db::to_string(e.status)) +
                   ": only a finished experiment can be re-run");
  }
  const std::int64_t copy = store_.add_experiment({e.type, e.plan_json, submitted_by, id});
  wake_.notify_all();
  return copy;
}

void Scheduler::pause(const std::string& why) {
  store_.set_setting(kPausedKey, "true");
  store_.log_event("queue", "paused: " + why);
}

void Scheduler::resume() {
  store_.set_setting(kPausedKey, "false");
  store_.log_event("queue", "resumed");
  wake_.notify_all();
}

bool Scheduler::paused() {
  return store_.setting(kPausedKey).value_or("false") == "true";
}

std::optional<std::int64_t> Scheduler::current() const {
  const std::lock_guard lock(mutex_);
  return current_;
}

bool Scheduler::run_next() {
  db::ExperimentRecord experiment;
  std::int64_t run_id = 0;
  std::stop_token stop;
  {
    const std::lock_guard lock(mutex_);
    if (stopping_ && worker_.joinable()) return false;
    if (paused()) return false;
    const auto queue = store_.queue();
    if (queue.empty()) return false;
    experiment = queue.front();
    const auto run = store_.start_experiment(experiment.id, {});
    if (!run) return true;  // left the queue meanwhile; look again
    run_id = *run;
    experiment = store_.experiment(experiment.id);
    current_ = experiment.id;
    stop_source_ = std::stop_source();
    stop = stop_source_.get_token();
  }
  beat();

  ExperimentOutcome outcome;
  std::optional<RunSetup> setup;
  try {
    setup = runner_.prepare(experiment);
    store_.update_run(run_id, setup->run);
  } catch (const std::exception& e) {
    outcome = failure(std::string("prepare: ") + e.what());
    setup.reset();
  }
  if (setup) {
    bool recording = false;
    try {
      if (recorder_ != nullptr) {
        recorder_->begin_run(run_id, setup->channels, setup->period_s);
        recording = true;
      }
      const RunContext context{experiment.id, run_id, stop,
                               recording ? &recorder_->queue() : nullptr, [this] { beat(); }};
      outcome = runner_.run(experiment, context);
    } catch (const std::exception& e) {
      outcome = failure(e.what());
    }
    if (recording) {
      const RecorderStats r = recorder_->end_run();
      if (outcome.timing) {
        outcome.timing->recorded_frames = r.frames;
        outcome.timing->dropped_frames = r.dropped;
      }
      if (r.dropped > 0 || r.gaps > 0 || r.malformed > 0 || r.write_errors > 0) {
        store_.log_event("recorder",
                         "run " + std::to_string(run_id) + ": " + std::to_string(r.dropped) +
                             " frames dropped, " + std::to_string(r.gaps) + " gaps, " +
                             std::to_string(r.malformed) + " malformed, " +
                             std::to_string(r.write_errors) + " write errors",
                         experiment.id);
      }
    }
  }
  finish(experiment, run_id, outcome);
  {
    const std::lock_guard lock(mutex_);
    current_.reset();
  }
  beat();
  return true;
}

void Scheduler::finish(const db::ExperimentRecord& experiment, std::int64_t run_id,
                       const ExperimentOutcome& outcome) {
  if (!outcome.metrics_json.empty()) store_.set_metrics(run_id, outcome.metrics_json);
  if (outcome.timing) store_.set_timing(run_id, *outcome.timing);
  if (outcome.trip) {
    db::TripRecord trip = *outcome.trip;
    trip.run_id = run_id;
    store_.add_trip(trip);
  }
  std::string message = outcome.message;
  if (outcome.kind == ExperimentOutcome::Kind::tripped && message.empty() && outcome.trip) {
    message = outcome.trip->reason;
  }
  const bool written = store_.transition(experiment.id, ExperimentStatus::running,
                                         final_status(outcome.kind), message);
  if (written && outcome.kind == ExperimentOutcome::Kind::tripped) {
    pause(name(experiment.id) + " tripped (" + message + ")");
  }
}

void Scheduler::start() {
  const std::lock_guard lock(mutex_);
  if (worker_.joinable()) return;
  stopping_ = false;
  worker_ = std::thread([this] {
    std::unique_lock lock(mutex_);
    while (!stopping_) {
      lock.unlock();
      bool ran = false;
      try {
        ran = run_next();
      } catch (const std::exception& e) {
        spdlog::error("scheduler: {}", e.what());
      }
      beat();
      lock.lock();
      if (!ran) wake_.wait_for(lock, std::chrono::milliseconds(100));
    }
  });
}

void Scheduler::stop() {
  {
    const std::lock_guard lock(mutex_);
    stopping_ = true;
    if (current_ && store_.transition(*current_, ExperimentStatus::running,
                                      ExperimentStatus::interrupted, "the daemon was stopped")) {
      stop_source_.request_stop();
    }
  }
  wake_.notify_all();
  if (worker_.joinable()) worker_.join();
}

}  // namespace jointrig
