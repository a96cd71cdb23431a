#pragma once
// Timing statistics of the real-time loop: histograms of wake-up latency (actual wake-up minus
// the absolute deadline) and compute time (end of the tick minus wake-up), and an overrun count.
//
// Histogram: `bins` linear bins of `bin_width_ns` covering [0, bins * bin_width_ns), plus one
// overflow bin; the exact maximum is kept beside them. Storage is allocated by the constructor;
// record() allocates nothing, takes no lock and is called by one thread only (the RT thread), so
// each bin is a relaxed atomic that the writer increments with a plain load and store and that
// any other thread may read while the loop runs. A snapshot taken during a run may be off by the
// ticks recorded while it was being copied, never more.
//
// Percentiles are read from the bins: the p-th percentile is the lower edge of the bin that holds
// the sample of rank ceil(p * n) (so with 1 us bins a latency of 3.7 us reads as 3 us, as
// cyclictest reports it); a rank in the overflow bin reads as the exact maximum.
//
// Per run and since start: begin_run() (outside the tick) remembers a snapshot as the baseline of
// the current run; the run's histogram is the difference from it. The run's maximum is exact:
// the RT thread resets it when it sees the run counter change (within one tick of begin_run()).

#include <atomic>
#include <cstddef>
#include <cstdint>
#include <memory>
#include <mutex>
#include <vector>

namespace jointrig {

/// A copy of a histogram, taken outside the tick.
struct HistogramSnapshot {
  std::int64_t bin_width_ns = 0;
  std::vector<std::uint64_t> counts;  ///< bins, then the overflow bin last
  std::uint64_t count = 0;            ///< total samples
  std::int64_t max_ns = 0;            ///< exact maximum (0 when empty)

  /// The q-quantile, 0 < q <= 1, as described above; 0 when empty.
  [[nodiscard]] std::int64_t percentile(double q) const;
  /// This snapshot minus an earlier one of the same histogram (bins and count; max is kept).
  [[nodiscard]] HistogramSnapshot minus(const HistogramSnapshot& earlier) const;
};

class Histogram {
 public:
  /// Throws std::invalid_argument for a non-positive width or zero bins.
  Histogram(std::int64_t bin_width_ns, std::size_t bins);

  /// RT thread only. Negative values count as 0.
  void record(std::int64_t value_ns) noexcept {
    const std::int64_t v = value_ns < 0 ? 0 : value_ns;
    const auto bin = static_cast<std::size_t>(v / width_ns_);
    auto& c = counts_[bin < bins_ ? bin : bins_];
    c.store(c.load(std::memory_order_relaxed) + 1, std::memory_order_relaxed);
    if (v > max_ns_.load(std::memory_order_relaxed)) max_ns_.store(v, std::memory_order_relaxed);
  }

  [[nodiscard]] HistogramSnapshot snapshot() const;
  [[nodiscard]] std::int64_t bin_width_ns() const { return width_ns_; }

 private:
  std::int64_t width_ns_;
  std::size_t bins_;
  std::unique_ptr<std::atomic<std::uint64_t>[]> counts_;  // bins_ + 1 (overflow)
  std::atomic<std::int64_t> max_ns_{0};
};

/// p50 / p99 / p99.9 / max of one histogram [ns].
struct PercentileSummary {
  std::uint64_t count = 0;
  std::int64_t p50_ns = 0;
  std::int64_t p99_ns = 0;
  std::int64_t p999_ns = 0;
  std::int64_t max_ns = 0;
};

PercentileSummary summarize(const HistogramSnapshot& h);

/// The figures of one period of time: a run, or everything since the loop started.
struct TimingSummary {
  std::uint64_t ticks = 0;     ///< ticks executed
  std::uint64_t overruns = 0;  ///< ticks that ended after the next deadline
  PercentileSummary wake_latency;
  PercentileSummary compute;
};

struct TimingReport {
  TimingSummary run;    ///< since the last begin_run() (since start if none)
  TimingSummary total;  ///< since construction
};

class TimingStats {
 public:
  struct Config {
    std::int64_t latency_bin_ns = 1000;  ///< 1 us bins, as cyclictest
    std::size_t latency_bins = 10000;    ///< up to 10 ms, overflow beyond
    std::int64_t compute_bin_ns = 100;   ///< 0.1 us bins
    std::size_t compute_bins = 10000;    ///< up to 1 ms, overflow beyond
  };

  TimingStats() : TimingStats(Config{}) {}
  explicit TimingStats(const Config& config);

  /// RT thread: one paced tick.
  void record(std::int64_t wake_latency_ns, std::int64_t compute_ns) noexcept {
    begin_record();
    latency_.record(wake_latency_ns);
    compute_.record(compute_ns);
    bump_max(run_max_latency_ns_, wake_latency_ns);
    bump_max(run_max_compute_ns_, compute_ns);
  }
  /// RT thread: one unpaced (fast mode) tick: no deadline, so no latency.
  void record_compute(std::int64_t compute_ns) noexcept {
    begin_record();
    compute_.record(compute_ns);
    bump_max(run_max_compute_ns_, compute_ns);
  }
  /// RT thread: the tick ended after the next deadline.
  void record_overrun() noexcept {
    overruns_.store(overruns_.load(std::memory_order_relaxed) + 1, std::memory_order_relaxed);
  }

  /// Outside the tick: starts a new run (the "run" half of report()).
  void begin_run();
  /// Outside the tick: the current figures.
  [[nodiscard]] TimingReport report() const;

  [[nodiscard]] HistogramSnapshot latency_snapshot() const { return latency_.snapshot(); }
  [[nodiscard]] HistogramSnapshot compute_snapshot() const { return compute_.snapshot(); }
  [[nodiscard]] std::uint64_t overruns() const { return overruns_.load(std::memory_order_relaxed); }

 private:
  void begin_record() noexcept {
    const std::uint32_t epoch = run_epoch_.load(std::memory_order_acquire);
    if (epoch != seen_epoch_) {
      seen_epoch_ = epoch;
      run_max_latency_ns_.store(0, std::memory_order_relaxed);
      run_max_compute_ns_.store(0, std::memory_order_relaxed);
    }
  }
  static void bump_max(std::atomic<std::int64_t>& m, std::int64_t v) noexcept {
    if (v > m.load(std::memory_order_relaxed)) m.store(v, std::memory_order_relaxed);
  }

  Histogram latency_;
  Histogram compute_;
  std::atomic<std::uint64_t> overruns_{0};
  std::atomic<std::uint32_t> run_epoch_{0};
  std::uint32_t seen_epoch_ = 0;  // RT thread only
  std::atomic<std::int64_t> run_max_latency_ns_{0};
  std::atomic<std::int64_t> run_max_compute_ns_{0};

  mutable std::mutex baseline_mutex_;  // never taken by the RT thread
  HistogramSnapshot latency_baseline_;
  HistogramSnapshot compute_baseline_;
  std::uint64_t overruns_baseline_ = 0;
};

}  // namespace jointrig
