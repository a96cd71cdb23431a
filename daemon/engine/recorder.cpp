#include "daemon/engine/recorder.hpp"

#include <spdlog/spdlog.h>

#include <stdexcept>

namespace jointrig {

Recorder::Recorder(db::Store& store, TelemetryQueue& queue, Config config)
    : store_(store), queue_(queue), config_(config), scratch_(1024) {
  if (config_.chunk_samples == 0) {
    throw std::invalid_argument("recorder.chunk_samples must be positive");
  }
}

Recorder::~Recorder() {
  stop();
}

void Recorder::start() {
  const std::lock_guard lock(mutex_);
  if (thread_.joinable()) return;
  stopping_ = false;
  thread_ = std::thread([this] {
    std::unique_lock lock(mutex_);
    while (!stopping_) {
      drain_locked();
      wake_.wait_for(lock, config_.poll_period, [this] { return stopping_; });
    }
  });
}

void Recorder::stop() {
  {
    const std::lock_guard lock(mutex_);
    stopping_ = true;
  }
  wake_.notify_all();
  if (thread_.joinable()) thread_.join();
}

bool Recorder::in_run() const {
  const std::lock_guard lock(mutex_);
  return in_run_;
}

void Recorder::begin_run(std::int64_t run_id, std::vector<std::string> channels, double period_s) {
  if (channels.empty() || channels.size() > kMaxTelemetryChannels) {
    throw std::invalid_argument("recorder.channels: 1 to " + std::to_string(kMaxTelemetryChannels) +
                                " channels (got " + std::to_string(channels.size()) + ")");
  }
  if (!(period_s > 0.0)) throw std::invalid_argument("recorder.period_s must be positive");
  const std::lock_guard lock(mutex_);
  if (in_run_) throw std::logic_error("Recorder::begin_run: a run is being recorded");
  drain_locked();  // whatever was queued before belongs to no run
  in_run_ = true;
  run_id_ = run_id;
  channels_ = std::move(channels);
  period_s_ = period_s;
  buffers_.assign(channels_.size(), {});
  for (auto& b : buffers_) b.reserve(config_.chunk_samples);
  chunk_first_ = 0;
  next_sample_ = 0;
  chunk_index_ = 0;
  drops_at_begin_ = queue_.dropped();
  stats_ = {};
  unstored_.store(0, std::memory_order_relaxed);
}

RecorderStats Recorder::end_run() {
  const std::lock_guard lock(mutex_);
  if (!in_run_) return {};
  while (drain_locked() > 0) {
  }
  flush_locked(true);
  stats_.dropped = queue_.dropped() - drops_at_begin_;
  stats_.discarded = discarded_;
  in_run_ = false;
  return stats_;
}

std::size_t Recorder::drain() {
  const std::lock_guard lock(mutex_);
  return drain_locked();
}

std::size_t Recorder::drain_locked() {
  std::size_t total = 0;
  for (;;) {
    const std::size_t n = queue_.pop(scratch_.data(), scratch_.size());
    if (n == 0) break;
    total += n;
    for (std::size_t i = 0; i < n; ++i) {
      const TelemetryFrame& f = scratch_[i];
      if (!in_run_) {
        ++discarded_;
        continue;
      }
      if (f.count != channels_.size()) {
        ++stats_.malformed;
        continue;
      }
      const auto sample = static_cast<std::int64_t>(f.sample);
      if (sample != next_sample_) {
        ++stats_.gaps;
        flush_locked(true);
        chunk_first_ = sample;
      }
      for (std::size_t c = 0; c < channels_.size(); ++c) buffers_[c].push_back(f.values[c]);
      next_sample_ = sample + 1;
      ++stats_.frames;
      if (buffers_.front().size() == config_.chunk_samples) flush_locked(false);
    }
  }
  return total;
}

// Writes the open chunks when full (or, with `partial`, whatever they hold).
void Recorder::flush_locked(bool partial) {
  if (!in_run_ || buffers_.empty() || buffers_.front().empty()) return;
  if (!partial && buffers_.front().size() < config_.chunk_samples) return;
  std::vector<db::SampleChunk> batch;
  batch.reserve(channels_.size());
  for (std::size_t c = 0; c < channels_.size(); ++c) {
    batch.push_back(
        {run_id_, channels_[c], chunk_index_, chunk_first_, period_s_, std::move(buffers_[c])});
    buffers_[c] = {};
    buffers_[c].reserve(config_.chunk_samples);
  }
  chunk_first_ += static_cast<std::int64_t>(batch.front().data.size());
  ++chunk_index_;
  write_locked(batch);
}

void Recorder::write_locked(std::vector<db::SampleChunk>& batch) {
  try {
    store_.write_chunks(batch);
    stats_.chunks_written += batch.size();
  } catch (const std::exception& e) {
    ++stats_.write_errors;
    stats_.unstored += batch.front().data.size();
    unstored_.fetch_add(batch.front().data.size(), std::memory_order_release);
    if (stats_.write_error.empty()) stats_.write_error = e.what();
    spdlog::error("recorder: run {}: cannot write chunk {}: {}", run_id_, batch.front().chunk_index,
                  e.what());
  }
}

}  // namespace jointrig
