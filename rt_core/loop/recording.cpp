#include "rt_core/loop/recording.hpp"

#include <algorithm>
#include <stdexcept>

namespace jointrig {

Recording::Recording(std::vector<std::string> names, std::size_t capacity, double period_s,
                     const std::vector<std::string>& kept)
    : names_(std::move(names)), capacity_(capacity), period_s_(period_s) {
  for (std::size_t i = 0; i < names_.size(); ++i) {
    if (std::find(names_.begin() + static_cast<std::ptrdiff_t>(i) + 1, names_.end(), names_[i]) !=
        names_.end()) {
      throw std::invalid_argument("recording: channel '" + names_[i] + "' is named twice");
    }
  }
  if (!(period_s > 0.0)) throw std::invalid_argument("recording: period_s must be positive");
  for (const auto& k : kept) {
    if (index(k) < 0) throw std::invalid_argument("recording: kept channel '" + k + "' is unknown");
  }
  int columns = 0;
  for (const auto& n : names_) {
    const bool keep = kept.empty() || std::find(kept.begin(), kept.end(), n) != kept.end();
    column_.push_back(keep ? columns++ : -1);
  }
  data_.assign(static_cast<std::size_t>(columns) * capacity_, 0.0);
  scratch_.assign(names_.size(), 0.0);
}

bool Recording::push(std::span<const double> row) noexcept {
  if (rows_ >= capacity_ || row.size() != names_.size()) {
    ++dropped_;
    return false;
  }
  for (std::size_t i = 0; i < row.size(); ++i) {
    if (column_[i] >= 0) data_[static_cast<std::size_t>(column_[i]) * capacity_ + rows_] = row[i];
  }
  ++rows_;
  return true;
}

int Recording::index(std::string_view name) const {
  const auto it = std::find(names_.begin(), names_.end(), name);
  return it == names_.end() ? -1 : static_cast<int>(it - names_.begin());
}

bool Recording::stores(std::string_view name) const {
  const int i = index(name);
  return i >= 0 && column_[static_cast<std::size_t>(i)] >= 0;
}

std::span<const double> Recording::channel(std::size_t i) const {
  if (i >= names_.size() || column_[i] < 0) {
    throw std::invalid_argument("recording keeps no samples of channel " +
                                (i < names_.size() ? "'" + names_[i] + "'" : std::to_string(i)));
  }
  return {data_.data() + static_cast<std::size_t>(column_[i]) * capacity_, rows_};
}

std::span<const double> Recording::channel(std::string_view name) const {
  const int i = index(name);
  if (i < 0) throw std::invalid_argument("recording has no channel '" + std::string(name) + "'");
  return channel(static_cast<std::size_t>(i));
}

}  // namespace jointrig
