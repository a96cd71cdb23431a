#include "daemon/scheduler/scheduler.hpp"

#include <spdlog/spdlog.h>

#include <algorithm>
#include <chrono>
#include <stdexcept>

namespace jointrig {

namespace {

using db::Conflict;
using db::ExperimentStatus;

constexpr const char* kPausedKey = "queue.paused";
constexpr const char* kPausedCauseKey = "queue.paused_cause";
constexpr const char* kPausedReasonKey = "queue.paused_reason";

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

// "N of M samples were not stored: <why>" when the recorder lost any of the run's frames.
std::optional<std::string> loss(const RecorderStats& r) {
  const std::uint64_t lost = r.unstored + r.dropped + r.malformed;
  if (lost == 0) return std::nullopt;
  std::string why;
  const auto add = [&why](const std::string& cause) { why += (why.empty() ? "" : "; ") + cause; };
  if (r.unstored > 0) add(r.write_error);
  if (r.dropped > 0) add(std::to_string(r.dropped) + " frames dropped on a full recorder queue");
  if (r.malformed > 0) add(std::to_string(r.malformed) + " malformed frames");
  return std::to_string(lost) + " of " + std::to_string(r.frames + r.dropped + r.malformed) +
         " samples were not stored: " + why;
}

constexpr std::uint64_t kMiB = std::uint64_t{1024} * 1024;

}  // namespace

QueueFull::QueueFull(std::size_t queued, std::size_t max_queued)
    : db::Conflict("the queue is full: " + std::to_string(queued) +
                   " experiments are queued and the cap is " + std::to_string(max_queued) +
                   " ([queue] max_queued of the daemon's configuration); wait for some to run "
                   "or cancel some"),
      max_queued_(max_queued) {}

Scheduler::Scheduler(db::Store& store, ExperimentRunner& runner, Recorder* recorder,
                     std::atomic<std::uint64_t>* heartbeat, std::size_t max_queued)
    : store_(store),
      runner_(runner),
      recorder_(recorder),
      heartbeat_(heartbeat),
      max_queued_(max_queued) {
  if (max_queued_ == 0) throw std::invalid_argument("max_queued must be at least 1");
  paused_ = store_.setting(kPausedKey).value_or("false") == "true";
  if (paused_) {
    paused_cause_ = store_.setting(kPausedCauseKey).value_or("operator");
    paused_reason_ = store_.setting(kPausedReasonKey).value_or("paused");
  }
  // A database from before the cap (or from a larger one) may hold more: nothing is dropped,
  // submits are refused until the queue is below the cap again.
  recovered_ = store_.interrupt_running("the daemon stopped while it ran; partial samples kept");
  order_ = store_.queue_ids();
  for (const auto id : recovered_) {
    store_.log_event("recovery", name(id) + " was running at startup: interrupted", id);
  }
  if (!recovered_.empty()) {
    pause(name(recovered_.front()) +
              " was interrupted: the daemon stopped while it ran. Check the rig, then resume the "
              "queue",
          "interrupted");
  }
}

std::pair<std::string, std::string> Scheduler::paused_reason() const {
  if (!paused()) return {};
  const std::lock_guard lock(pause_mutex_);
  return {paused_cause_, paused_reason_};
}

Scheduler::~Scheduler() {
  stop();
}

void Scheduler::beat() {
  if (heartbeat_ != nullptr) heartbeat_->fetch_add(1, std::memory_order_release);
}

std::int64_t Scheduler::submit(const std::string& type, const std::string& plan_json,
                               const std::string& submitted_by) {
  std::int64_t id = 0;
  {
    const std::lock_guard lock(mutex_);
    if (order_.size() >= max_queued_) throw QueueFull(order_.size(), max_queued_);
    id = store_.add_experiment({type, plan_json, submitted_by, {}});
    const std::lock_guard view(view_mutex_);
    order_.push_back(id);
  }
  wake_.notify_all();
  return id;
}

std::int64_t Scheduler::submit_with(const std::function<std::int64_t()>& insert) {
  std::int64_t id = 0;
  {
    const std::lock_guard lock(mutex_);
    if (order_.size() >= max_queued_) throw QueueFull(order_.size(), max_queued_);
    id = insert();
    const std::lock_guard view(view_mutex_);
    order_.push_back(id);
  }
  wake_.notify_all();
  return id;
}

std::size_t Scheduler::queued() const {
  const std::lock_guard view(view_mutex_);
  return order_.size();
}

Scheduler::QueueState Scheduler::queue_state() const {
  const std::lock_guard view(view_mutex_);
  return {order_, current_};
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
  const std::lock_guard view(view_mutex_);
  std::erase(order_, id);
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
  for (const auto q : order_) {
    if (q != id) order.push_back(q);
  }
  if (position > order.size()) {
    throw std::invalid_argument("position must be between 0 and " + std::to_string(order.size()) +
                                " (got " + std::to_string(position) + ")");
  }
  order.insert(order.begin() + static_cast<std::ptrdiff_t>(position), id);
  store_.reorder_queue(order);
  {
    const std::lock_guard view(view_mutex_);
    order_ = std::move(order);
  }
  wake_.notify_all();
}

std::int64_t Scheduler::rerun(std::int64_t id, const std::string& submitted_by) {
  const db::ExperimentRecord e = store_.experiment(id);
  if (!db::is_final(e.status)) {
    throw Conflict(name(id) + " is " + std::string(db::to_string(e.status)) +
                   ": only a finished experiment can be re-run");
  }
  std::int64_t copy = 0;
  {
    const std::lock_guard lock(mutex_);
    if (order_.size() >= max_queued_) throw QueueFull(order_.size(), max_queued_);
    copy = store_.add_experiment({e.type, e.plan_json, submitted_by, id});
    const std::lock_guard view(view_mutex_);
    order_.push_back(copy);
  }
  wake_.notify_all();
  return copy;
}

void Scheduler::pause(const std::string& why, const std::string& cause) {
  {
    const std::lock_guard lock(pause_mutex_);
    paused_cause_ = cause;
    paused_reason_ = why;
    deferred_pause_.reset();  // this one supersedes it, and is stored now
  }
  paused_.store(true, std::memory_order_release);
  store_pause(why, cause);
}

void Scheduler::pause_now(const std::string& why, const std::string& cause) noexcept {
  try {
    const std::lock_guard lock(pause_mutex_);
    paused_cause_ = cause;
    paused_reason_ = why;
    deferred_pause_.emplace(why, cause);
  } catch (...) {
    // Out of memory for the sentence: the flag below is what stops the queue.
  }
  paused_.store(true, std::memory_order_release);
  wake_.notify_all();
}

bool Scheduler::store_deferred_pause() noexcept {
  std::optional<std::pair<std::string, std::string>> pending;
  {
    const std::lock_guard lock(pause_mutex_);
    pending.swap(deferred_pause_);
  }
  if (!pending || !paused()) return false;
  store_pause(pending->first, pending->second);
  return true;
}

void Scheduler::store_pause(const std::string& why, const std::string& cause) noexcept {
  try {
    spdlog::warn("scheduler: queue paused ({}): {}", cause, why);
    store_.set_setting(kPausedKey, "true");
    store_.set_setting(kPausedCauseKey, cause);
    store_.set_setting(kPausedReasonKey, why);
    store_.log_event("queue", "paused: " + why);
  } catch (const std::exception& e) {
    try {
      spdlog::error("scheduler: queue paused ({}), but the pause is not stored: {}", why, e.what());
    } catch (...) {
    }
  }
}

void Scheduler::resume() {
  store_.set_setting(kPausedKey, "false");
  paused_.store(false, std::memory_order_release);
  {
    const std::lock_guard lock(pause_mutex_);
    paused_cause_.clear();
    paused_reason_.clear();
    deferred_pause_.reset();
  }
  try {
    store_.log_event("queue", "resumed");
  } catch (const std::exception& e) {
    spdlog::error("scheduler: queue resumed, but the event is not stored: {}", e.what());
  }
  wake_.notify_all();
}

std::optional<std::string> Scheduler::no_room_for(const RunSetup& setup) const {
  if (setup.expected_samples == 0) return std::nullopt;
  const auto free = store_.free_bytes();
  if (!free) return std::nullopt;
  const long double data = static_cast<long double>(setup.expected_samples) *
                           static_cast<long double>(setup.channels.size()) * sizeof(double);
  const long double needed = data * 1.25L + static_cast<long double>(16 * kMiB);
  if (needed <= static_cast<long double>(*free)) return std::nullopt;
  const auto mib = [](long double bytes) {
    return std::to_string(static_cast<std::uint64_t>(bytes / static_cast<long double>(kMiB)));
  };
  return "not enough free space for the run's samples: the database's filesystem (" +
         store_.path() + ") has " + mib(*free) + " MiB free, the run needs about " + mib(needed) +
         " MiB (" + std::to_string(setup.expected_samples) + " samples x " +
         std::to_string(setup.channels.size()) + " channels x 8 bytes, plus a quarter and 16 MiB)";
}

std::optional<std::int64_t> Scheduler::current() const {
  const std::lock_guard view(view_mutex_);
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
    const auto head = store_.queue_head();
    if (!head) return false;
    experiment = *head;
    const auto run = store_.start_experiment(experiment.id, {});
    if (!run) {  // left the queue meanwhile: read the queue again, and look again
      auto order = store_.queue_ids();
      const std::lock_guard view(view_mutex_);
      order_ = std::move(order);
      return true;
    }
    run_id = *run;
    experiment = store_.experiment(experiment.id);
    const std::lock_guard view(view_mutex_);
    std::erase(order_, experiment.id);
    current_ = experiment.id;
    stop_source_ = std::stop_source();
    stop = stop_source_.get_token();
  }
  beat();

  ExperimentOutcome outcome;
  std::optional<RunSetup> setup;
  try {
    setup = runner_.prepare(experiment);
    if (setup->run.period_s <= 0.0) setup->run.period_s = setup->period_s;
    store_.update_run(run_id, setup->run);
    if (const auto refusal = no_room_for(*setup)) {
      outcome = failure(*refusal);
      setup.reset();
    }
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
      const RunContext context{experiment.id,
                               run_id,
                               stop,
                               recording ? &recorder_->queue() : nullptr,
                               [this] { beat(); },
                               recording ? &recorder_->unstored_samples() : nullptr};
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
      if (const auto lost = loss(r)) {
        // A run the runner stopped because the store lost samples (no operator asked) ends
        // cancelled by the runner's reckoning; it failed.
        const bool stopped_for_loss =
            outcome.kind == ExperimentOutcome::Kind::cancelled && !stop.stop_requested();
        if (outcome.kind == ExperimentOutcome::Kind::completed || stopped_for_loss) {
          outcome.kind = ExperimentOutcome::Kind::failed;
          outcome.message = *lost + (stopped_for_loss ? "; the run was stopped at the loss" : "");
        } else {
          outcome.message += (outcome.message.empty() ? "" : "; ") + *lost;
        }
      }
      if (r.dropped > 0 || r.gaps > 0 || r.malformed > 0 || r.write_errors > 0) {
        try {
          store_.log_event("recorder",
                           "run " + std::to_string(run_id) + ": " + std::to_string(r.dropped) +
                               " frames dropped, " + std::to_string(r.gaps) + " gaps, " +
                               std::to_string(r.malformed) + " malformed, " +
                               std::to_string(r.write_errors) + " write errors",
                           experiment.id);
        } catch (const std::exception& e) {
          spdlog::error("scheduler: run {}: cannot log the recorder's figures: {}", run_id,
                        e.what());
        }
      }
    }
  }
  finish(experiment, run_id, outcome);
  {
    const std::lock_guard lock(mutex_);
    const std::lock_guard view(view_mutex_);
    current_.reset();
  }
  beat();
  return true;
}

// Never throws: the queue's state in memory is right whatever the store does.
void Scheduler::finish(const db::ExperimentRecord& experiment, std::int64_t run_id,
                       const ExperimentOutcome& outcome) {
  std::string message = outcome.message;
  if (outcome.kind == ExperimentOutcome::Kind::tripped && message.empty() && outcome.trip) {
    message = outcome.trip->reason;
  }
  // In memory first: the next experiment must not start on a tripped rig, stored or not.
  if (outcome.kind == ExperimentOutcome::Kind::tripped) {
    pause(name(experiment.id) + " tripped (" + message +
              "): an admin resets the rig, then the queue "
              "is resumed",
          "trip");
  }
  UnstoredEnd end{run_id,
                  {outcome.metrics_json, outcome.timing, outcome.trip},
                  final_status(outcome.kind),
                  message,
                  {}};
  try {
    store_.finish_run(experiment.id, run_id, end.results, end.status, end.message);
  } catch (const std::exception& e) {
    // A store that cannot record the end of a run cannot record the next one either: hold the
    // queue until an operator has looked. The end stays in memory (the API shows it) and is
    // written again while the queue is idle; if the process ends first, the experiment is
    // `running` in the file and becomes `interrupted` at the next start.
    spdlog::error("scheduler: cannot store the end of {} ({}): {}", name(experiment.id),
                  std::string(db::to_string(end.status)), e.what());
    end.error = e.what();
    {
      const std::lock_guard lock(unstored_mutex_);
      unstored_.insert_or_assign(experiment.id, std::move(end));
    }
    pause("the store refused the end of " + name(experiment.id) + " (" + e.what() +
              "); it is kept in memory and written again while the queue is idle",
          "store");
  }
}

std::optional<Scheduler::UnstoredEnd> Scheduler::unstored_end(std::int64_t experiment_id) const {
  const std::lock_guard lock(unstored_mutex_);
  const auto it = unstored_.find(experiment_id);
  if (it == unstored_.end()) return std::nullopt;
  return it->second;
}

std::size_t Scheduler::store_unstored_ends() noexcept {
  std::map<std::int64_t, UnstoredEnd> pending;
  {
    const std::lock_guard lock(unstored_mutex_);
    pending.swap(unstored_);
  }
  for (auto it = pending.begin(); it != pending.end();) {
    const auto& [id, end] = *it;
    try {
      store_.finish_run(id, end.run_id, end.results, end.status, end.message);
      spdlog::info("scheduler: the end of {} ({}) is stored now", name(id),
                   std::string(db::to_string(end.status)));
      try {
        store_.log_event("recovery", "the end of " + name(id) + " is stored now", id);
      } catch (const std::exception&) {
        // The end is what counts; the event is a courtesy.
      }
      it = pending.erase(it);
    } catch (const std::exception& e) {
      it->second.error = e.what();
      ++it;
    }
  }
  const std::lock_guard lock(unstored_mutex_);
  unstored_.merge(pending);  // a newer end of the same experiment (none can exist) would win
  return unstored_.size();
}

void Scheduler::start() {
  const std::lock_guard lock(mutex_);
  if (worker_.joinable()) return;
  stopping_ = false;
  worker_ = std::thread([this] {
    auto next_retry = std::chrono::steady_clock::now();
    std::unique_lock lock(mutex_);
    while (!stopping_) {
      lock.unlock();
      store_deferred_pause();
      bool ran = false;
      try {
        ran = run_next();
      } catch (const std::exception& e) {
        spdlog::error("scheduler: {}", e.what());
      }
      if (!ran && std::chrono::steady_clock::now() >= next_retry) {
        store_unstored_ends();
        next_retry = std::chrono::steady_clock::now() + std::chrono::seconds(1);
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
    if (current_) {
      bool written = false;
      try {
        written = store_.transition(*current_, ExperimentStatus::running,
                                    ExperimentStatus::interrupted, "the daemon was stopped");
      } catch (const std::exception& e) {
        // Still running in the file: the next start marks it interrupted.
        spdlog::error("scheduler: cannot store the interruption of {}: {}", name(*current_),
                      e.what());
        written = true;
      }
      if (written) {
        stop_source_.request_stop();
        pause(name(*current_) +
                  " was interrupted: the daemon stopped while it ran. Check the rig, then resume "
                  "the queue",
              "interrupted");
      }
    }
  }
  wake_.notify_all();
  if (worker_.joinable()) worker_.join();
  store_deferred_pause();
  store_unstored_ends();  // a last try; what remains becomes `interrupted` at the next start
}

}  // namespace jointrig
