#pragma once
// Recording of an experiment: named channels sampled at Ts, in SI units, in buffers allocated
// before the run, so that push() in the tick never allocates.
//
// ChannelSource is how a rig offers channels beyond Sensors (a simulation's ground truth, a
// drive's temperature): names are fixed at construction, sample() writes one value per name.

#include <cstddef>
#include <span>
#include <string>
#include <string_view>
#include <vector>

namespace jointrig {

class ChannelSource {
 public:
  virtual ~ChannelSource() = default;
  /// Names of the extra channels, fixed for the source's lifetime.
  [[nodiscard]] virtual std::span<const std::string_view> channel_names() const = 0;
  /// Writes the present value of each channel into out (out.size() == channel_names().size()).
  virtual void sample_channels(std::span<double> out) const noexcept = 0;
};

class Recording {
 public:
  Recording() = default;
  /// Allocates room for `capacity` rows of `names.size()` channels; names must be unique.
  /// With `kept` (a subset of `names`), every row still has every channel (next_row(): what the
  /// daemon streams to its recorder), but only the kept channels' samples are stored: a long
  /// paced run keeps in memory just what its metrics need.
  Recording(std::vector<std::string> names, std::size_t capacity, double period_s,
            const std::vector<std::string>& kept = {});

  /// Appends one row (row.size() == channels()); false, and counted as dropped, when full.
  bool push(std::span<const double> row) noexcept;
  /// The row being written, to fill in place before commit_row() (avoids a copy in the tick).
  [[nodiscard]] std::span<double> next_row() noexcept { return {scratch_.data(), scratch_.size()}; }
  bool commit_row() noexcept { return push(scratch_); }
  void clear() noexcept {
    rows_ = 0;
    dropped_ = 0;
  }

  [[nodiscard]] std::size_t rows() const { return rows_; }
  [[nodiscard]] std::size_t capacity() const { return capacity_; }
  [[nodiscard]] std::size_t channels() const { return names_.size(); }
  [[nodiscard]] std::size_t dropped() const { return dropped_; }
  [[nodiscard]] double period_s() const { return period_s_; }
  [[nodiscard]] const std::vector<std::string>& names() const { return names_; }
  /// Index of a channel, or -1.
  [[nodiscard]] int index(std::string_view name) const;
  [[nodiscard]] bool has(std::string_view name) const { return index(name) >= 0; }
  /// True when the samples of channel `name` are stored (see `kept` above).
  [[nodiscard]] bool stores(std::string_view name) const;
  /// The recorded samples of one channel; throws std::invalid_argument for an unknown name or a
  /// channel whose samples are not kept.
  [[nodiscard]] std::span<const double> channel(std::string_view name) const;
  [[nodiscard]] std::span<const double> channel(std::size_t i) const;

 private:
  std::vector<std::string> names_;
  std::vector<int> column_;   // storage column of each channel, -1 if not kept
  std::vector<double> data_;  // column-major: column c at [c * capacity_, c * capacity_ + rows_)
  std::vector<double> scratch_;
  std::size_t capacity_ = 0;
  std::size_t rows_ = 0;
  std::size_t dropped_ = 0;
  double period_s_ = 0.0;
};

}  // namespace jointrig
