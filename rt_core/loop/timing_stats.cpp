#include "rt_core/loop/timing_stats.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace jointrig {

std::int64_t HistogramSnapshot::percentile(double q) const {
  if (count == 0 || counts.empty()) return 0;
  const double clamped = std::clamp(q, 0.0, 1.0);
  const auto rank = std::max<std::uint64_t>(
      1, static_cast<std::uint64_t>(std::ceil(clamped * static_cast<double>(count))));
  std::uint64_t cumulative = 0;
  const std::size_t overflow = counts.size() - 1;
  for (std::size_t i = 0; i < overflow; ++i) {
    cumulative += counts[i];
    if (cumulative >= rank) return std::min(static_cast<std::int64_t>(i) * bin_width_ns, max_ns);
  }
  return max_ns;
}

HistogramSnapshot HistogramSnapshot::minus(const HistogramSnapshot& earlier) const {
  HistogramSnapshot d = *this;
  if (earlier.counts.empty()) return d;
  if (earlier.counts.size() != counts.size() || earlier.bin_width_ns != bin_width_ns) {
    throw std::invalid_argument("HistogramSnapshot::minus: snapshots of different histograms");
  }
  for (std::size_t i = 0; i < counts.size(); ++i) d.counts[i] -= earlier.counts[i];
  d.count -= earlier.count;
  return d;
}

Histogram::Histogram(std::int64_t bin_width_ns, std::size_t bins)
    : width_ns_(bin_width_ns), bins_(bins) {
  if (bin_width_ns <= 0) throw std::invalid_argument("histogram.bin_width_ns must be positive");
  if (bins == 0) throw std::invalid_argument("histogram.bins must be positive");
  counts_ = std::make_unique<std::atomic<std::uint64_t>[]>(bins + 1);
  for (std::size_t i = 0; i <= bins; ++i) counts_[i].store(0, std::memory_order_relaxed);
}

HistogramSnapshot Histogram::snapshot() const {
  HistogramSnapshot s;
  s.bin_width_ns = width_ns_;
  s.counts.resize(bins_ + 1);
  // The count is the sum of the copied bins, so that the ranks stay consistent with them.
  for (std::size_t i = 0; i <= bins_; ++i) s.counts[i] = counts_[i].load(std::memory_order_relaxed);
  s.count = 0;
  for (const auto c : s.counts) s.count += c;
  s.max_ns = max_ns_.load(std::memory_order_relaxed);
  return s;
}

PercentileSummary summarize(const HistogramSnapshot& h) {
  return {h.count, h.percentile(0.50), h.percentile(0.99), h.percentile(0.999),
          h.count == 0 ? 0 : h.max_ns};
}

TimingStats::TimingStats(const Config& config)
    : latency_(config.latency_bin_ns, config.latency_bins),
      compute_(config.compute_bin_ns, config.compute_bins) {}

void TimingStats::begin_run() {
  const std::lock_guard lock(baseline_mutex_);
  run_epoch_.fetch_add(1, std::memory_order_release);
  latency_baseline_ = latency_.snapshot();
  compute_baseline_ = compute_.snapshot();
  overruns_baseline_ = overruns();
}

TimingReport TimingStats::report() const {
  const HistogramSnapshot lat = latency_.snapshot();
  const HistogramSnapshot comp = compute_.snapshot();
  const std::uint64_t over = overruns();
  TimingReport r;
  r.total = {comp.count, over, summarize(lat), summarize(comp)};

  const std::lock_guard lock(baseline_mutex_);
  HistogramSnapshot run_lat = lat.minus(latency_baseline_);
  HistogramSnapshot run_comp = comp.minus(compute_baseline_);
  if (!latency_baseline_.counts.empty()) {
    run_lat.max_ns = run_max_latency_ns_.load(std::memory_order_relaxed);
    run_comp.max_ns = run_max_compute_ns_.load(std::memory_order_relaxed);
  }
  r.run = {run_comp.count, over - overruns_baseline_, summarize(run_lat), summarize(run_comp)};
  return r;
}

}  // namespace jointrig
