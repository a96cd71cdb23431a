#pragma once
// The recorder: the one consumer of the telemetry queue. A thread drains the frames the tick
// pushed (all channels of one tick each), cuts them into per-channel chunks of chunk_samples
// samples and writes every batch of full chunks in one store transaction. The tick never
// touches the database; a full queue drops frames there, and the recorder reports the drops.
//
// A chunk holds consecutive samples only: when a frame's sample index is not the next one
// (frames were dropped), the open chunks are closed and the next chunk starts at the new index,
// so the stored first_sample of every chunk places it in time exactly.
//
// A batch the store refuses (a full disk, an I/O error) is lost: the recorder logs it, counts
// its frames (unstored_samples(), an atomic that the runner may poll to stop a run whose samples
// cannot be kept) and keeps the store's first error, so that the scheduler can fail the run
// with the loss named instead of completing it.
//
// begin_run() / end_run() are called by the scheduler around an experiment; frames that arrive
// outside a run are discarded and counted. drain() may also be called directly (tests, or a
// recorder without its thread); all methods are mutually exclusive.

#include <atomic>
#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include "db/store.hpp"
#include "rt_core/loop/telemetry.hpp"

namespace jointrig {

struct RecorderStats {
  std::uint64_t frames = 0;          ///< frames recorded into the run
  std::uint64_t chunks_written = 0;  ///< chunk rows written (all channels)
  std::uint64_t dropped = 0;         ///< frames the tick dropped on a full queue during the run
  std::uint64_t gaps = 0;            ///< discontinuities in the sample index
  std::uint64_t malformed = 0;       ///< frames whose channel count did not match the run's
  std::uint64_t discarded = 0;       ///< frames outside any run (since construction)
  std::uint64_t write_errors = 0;    ///< batches the store refused (logged; samples lost)
  std::uint64_t unstored = 0;        ///< frames recorded whose samples the store refused
  std::string write_error;           ///< the store's first refusal in the run, if any
};

class Recorder {
 public:
  struct Config {
    std::size_t chunk_samples = 4096;          ///< samples per chunk (0.5 s at 8 kHz)
    std::chrono::milliseconds poll_period{5};  ///< thread's sleep between drains
  };

  Recorder(db::Store& store, TelemetryQueue& queue, Config config);
  Recorder(db::Store& store, TelemetryQueue& queue) : Recorder(store, queue, Config{}) {}
  ~Recorder();
  Recorder(const Recorder&) = delete;
  Recorder& operator=(const Recorder&) = delete;

  void start();
  void stop();

  /// Starts recording into `run_id`; channel names in frame order (at most
  /// kMaxTelemetryChannels, std::invalid_argument otherwise). Throws std::logic_error inside a
  /// run.
  void begin_run(std::int64_t run_id, std::vector<std::string> channels, double period_s);
  /// Drains the queue, writes the partial chunks and ends the run; returns its figures.
  RecorderStats end_run();
  /// Pops what is queued and writes full chunks. Returns the frames popped.
  std::size_t drain();

  [[nodiscard]] TelemetryQueue& queue() { return queue_; }
  [[nodiscard]] bool in_run() const;
  /// Frames of the current run (since begin_run) whose samples the store refused. Grows as
  /// soon as a batch fails; readable from any thread without the recorder's lock.
  [[nodiscard]] const std::atomic<std::uint64_t>& unstored_samples() const { return unstored_; }

 private:
  std::size_t drain_locked();
  void flush_locked(bool partial);
  void write_locked(std::vector<db::SampleChunk>& batch);

  db::Store& store_;
  TelemetryQueue& queue_;
  Config config_;

  mutable std::mutex mutex_;
  bool in_run_ = false;
  std::int64_t run_id_ = 0;
  std::vector<std::string> channels_;
  double period_s_ = 0.0;
  std::vector<std::vector<double>> buffers_;  // one per channel, the open chunk
  std::int64_t chunk_first_ = 0;              // sample index of the open chunk's first sample
  std::int64_t next_sample_ = 0;
  std::int64_t chunk_index_ = 0;
  std::uint64_t drops_at_begin_ = 0;
  RecorderStats stats_;
  std::uint64_t discarded_ = 0;
  std::vector<TelemetryFrame> scratch_;

  std::atomic<std::uint64_t> unstored_{0};

  std::thread thread_;
  std::condition_variable wake_;
  bool stopping_ = false;
};

}  // namespace jointrig
