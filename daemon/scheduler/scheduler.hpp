#pragma once
// The experiment scheduler: a persistent queue over the store, one experiment at a time.
//
//   queued -> running -> completed | failed | tripped | cancelled | interrupted
//   queued -> cancelled
//
// Every transition is written to the store before it takes effect: an experiment is `running`
// in the database before the runner is called, `cancelled` before the abort reaches the
// runner, `interrupted` before a shutdown stops it. A final state the runner reports is written
// only if the experiment is still running (an abort already wrote its own). On construction,
// experiments left `running` by a previous process become `interrupted`; their partial samples
// stay. A trip pauses the queue (persisted, like pause()), so that nothing else runs until an
// operator has looked and resumed; the supervisor's latch itself is cleared only by its reset.
// So does an interrupted run: an experiment that the daemon's stop interrupted, or that a new
// process finds `running` (the last one died), pauses the queue with cause "interrupted", so that
// after a restart nothing runs before an operator has checked the rig and resumed.
//
// The pause lives in memory first: pause() and a trip take effect at once and then try to write
// it to the store; a store that refuses (a full disk) is logged and changes neither the answer
// nor the state. The e-stop's pause (pause_now()) does not even wait for the store: the worker
// writes it right after, so that a busy or failing database cannot delay the e-stop's answer.
// resume() writes first and resumes only once it is stored (a resume that is lost is safe, a
// pause that is lost is not).
//
// A run's end that the store refuses (a full disk) is not lost either: it is kept in memory
// (unstored_end()), the API shows the experiment `failed` with the store's error instead of
// `running`, the queue pauses with cause "store", and the worker writes the end again while the
// queue is idle. If the process ends first, the experiment is `running` in the file and becomes
// `interrupted` at the next start, as after a kill -9.
//
// No silent loss: a run whose samples were not all stored (the store refused a batch, the tick
// dropped frames on a full recorder queue, frames were malformed) is never `completed`: it ends
// `failed` with "N of M samples were not stored: <why>", also when the runner stopped it for the
// loss (it reports that as cancelled; an operator's abort stays cancelled). Before a run starts,
// the database's filesystem must have room for its expected samples (RunSetup::expected_samples x
// channels x 8 bytes, plus a quarter and 16 MiB), or the run fails unrun. A run's metrics, timing,
// trip and final state are written in one transaction (Store::finish_run).
//
// The queue is capped (max_queued, the configuration's [queue] max_queued): a submit or a re-run
// beyond it throws QueueFull and stores nothing. A submit costs the same whatever the queue's
// length: the cap is checked against the queue kept in memory, and the run that starts next is
// read as the head alone.
//
// The queue's order and the running experiment are mirrored in memory (every change of the
// queue goes through this class, after the store has taken it), so that reading them (queued(),
// queue_state(), current()) never waits for the store: the e-stop's answer carries them, and a
// long write under the queue's lock must not delay it.
//
// Errors: an unknown id throws db::NotFound, a request that does not fit the experiment's state
// (cancel a running or finished one, abort one that is not running, move one that is not
// queued, re-run one that has not finished) throws db::Conflict; both name the experiment and
// change nothing.

#include <atomic>
#include <condition_variable>
#include <cstdint>
#include <functional>
#include <map>
#include <mutex>
#include <optional>
#include <stop_token>
#include <string>
#include <thread>
#include <utility>
#include <vector>

#include "daemon/engine/experiment_runner.hpp"
#include "daemon/engine/recorder.hpp"
#include "db/store.hpp"

namespace jointrig {

/// A submit or re-run refused because the queue holds max_queued experiments already; what()
/// names the cap and the configuration key.
class QueueFull : public db::Conflict {
 public:
  QueueFull(std::size_t queued, std::size_t max_queued);
  [[nodiscard]] std::size_t max_queued() const { return max_queued_; }

 private:
  std::size_t max_queued_;
};

class Scheduler {
 public:
  /// The default of [queue] max_queued.
  static constexpr std::size_t kDefaultMaxQueued = 1000;

  /// `recorder` (optional) records telemetry; `heartbeat` (optional) is bumped by the worker
  /// and by RunContext::alive (the supervisor's watchdog input); `max_queued` caps the queue.
  Scheduler(db::Store& store, ExperimentRunner& runner, Recorder* recorder = nullptr,
            std::atomic<std::uint64_t>* heartbeat = nullptr,
            std::size_t max_queued = kDefaultMaxQueued);
  ~Scheduler();
  Scheduler(const Scheduler&) = delete;
  Scheduler& operator=(const Scheduler&) = delete;

  /// Experiments that construction found `running` and marked `interrupted`.
  [[nodiscard]] const std::vector<std::int64_t>& recovered() const { return recovered_; }

  /// Queues a new experiment at the end; returns its id. QueueFull at the cap.
  std::int64_t submit(const std::string& type, const std::string& plan_json,
                      const std::string& submitted_by);
  /// Queues a new experiment that `insert` writes to the store (one queued experiment, with rows
  /// of its own in the same transaction: Store::add_acceptance); returns what `insert` returns.
  /// QueueFull at the cap (then `insert` is not called); what `insert` throws propagates.
  std::int64_t submit_with(const std::function<std::int64_t()>& insert);
  /// queued -> cancelled.
  void cancel(std::int64_t id);
  /// running -> cancelled, then asks the runner to stop.
  void abort(std::int64_t id);
  /// Moves a queued experiment to `position` (0 = next); std::invalid_argument naming
  /// "position" when out of range.
  void move(std::int64_t id, std::size_t position);
  /// Queues a copy of a finished experiment (same type and plan); returns the new id. QueueFull
  /// at the cap.
  std::int64_t rerun(std::int64_t id, const std::string& submitted_by);

  /// Pauses at once; never throws for a store that cannot record it (logged). `cause` is one of
  /// web/API.md's Queue.paused_cause ("operator", "estop", "trip", "interrupted", "store"),
  /// `why` the sentence an operator reads; both are stored with the pause and survive a restart.
  void pause(const std::string& why = "paused by operator", const std::string& cause = "operator");
  /// The e-stop's pause: in memory at once, without touching the store or the log, so that
  /// nothing delays the e-stop's answer; the worker stores it right after (store_deferred_pause).
  /// Never throws.
  void pause_now(const std::string& why, const std::string& cause) noexcept;
  /// Writes a pause_now() that is not stored yet (the worker does this at once); false when
  /// there was none, or the queue was resumed meanwhile. Never throws (a store error is logged).
  bool store_deferred_pause() noexcept;
  /// Writes the resume, then resumes; a store error propagates and the queue stays paused.
  void resume();
  [[nodiscard]] bool paused() const { return paused_.load(std::memory_order_acquire); }
  /// Why the queue is paused: {cause, sentence}; empty strings when it is not.
  [[nodiscard]] std::pair<std::string, std::string> paused_reason() const;
  /// Experiments queued now, and the cap.
  [[nodiscard]] std::size_t queued() const;
  /// The queue as one consistent snapshot: its order (next first) and the running experiment.
  struct QueueState {
    std::vector<std::int64_t> order;
    std::optional<std::int64_t> running;
  };
  [[nodiscard]] QueueState queue_state() const;
  [[nodiscard]] std::size_t max_queued() const { return max_queued_; }
  /// The experiment being run, if any.
  [[nodiscard]] std::optional<std::int64_t> current() const;

  /// The end of a run that the store refused, kept in memory until it is stored.
  struct UnstoredEnd {
    std::int64_t run_id = 0;
    db::RunResults results;
    db::ExperimentStatus status = db::ExperimentStatus::failed;  ///< the end the run reached
    std::string message;                                         ///< its message
    std::string error;                                           ///< why the store refused it
  };
  /// The experiment's end that is not stored yet, if any.
  [[nodiscard]] std::optional<UnstoredEnd> unstored_end(std::int64_t experiment_id) const;
  /// Tries to store every end kept in memory (the worker does this every second while the queue
  /// is idle); returns how many are still not stored. Never throws.
  std::size_t store_unstored_ends() noexcept;

  /// Runs the head of the queue to its end in the calling thread. Returns false when there was
  /// nothing to run (queue empty or paused).
  bool run_next();

  /// Starts the worker thread that runs the queue.
  void start();
  /// Stops the worker: a running experiment becomes interrupted and is asked to stop.
  void stop();

 private:
  void finish(const db::ExperimentRecord& experiment, std::int64_t run_id,
              const ExperimentOutcome& outcome);
  /// Why a run with `setup` does not fit on the database's filesystem, if it does not.
  [[nodiscard]] std::optional<std::string> no_room_for(const RunSetup& setup) const;
  void beat();
  void store_pause(const std::string& why, const std::string& cause) noexcept;

  db::Store& store_;
  ExperimentRunner& runner_;
  Recorder* recorder_;
  std::atomic<std::uint64_t>* heartbeat_;
  std::vector<std::int64_t> recovered_;
  std::atomic<bool> paused_{false};
  mutable std::mutex pause_mutex_;  // the two below; never held with mutex_ taken after it
  std::string paused_cause_;
  std::string paused_reason_;
  std::optional<std::pair<std::string, std::string>> deferred_pause_;  // {why, cause}
  mutable std::mutex unstored_mutex_;  // unstored_; never held while another is taken
  std::map<std::int64_t, UnstoredEnd> unstored_;
  std::size_t max_queued_;

  mutable std::mutex mutex_;  // queue decisions; never held while the runner runs
  // The queue in memory: written with both mutex_ and view_mutex_ held (after the store took the
  // change), read with either. view_mutex_ is never held while a store call runs or another
  // lock is taken.
  mutable std::mutex view_mutex_;
  std::vector<std::int64_t> order_;  // the queued experiments, next first
  std::optional<std::int64_t> current_;
  std::stop_source stop_source_;

  std::condition_variable wake_;
  std::thread worker_;
  bool stopping_ = false;
};

}  // namespace jointrig
