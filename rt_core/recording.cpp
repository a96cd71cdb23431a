#include "rt_core/recording.hpp"

#include <algorithm>
#include <stdexcept>

namespace jointrig {

Recording::Recording(std::vector<std::string> names, std::size_t capacity, double period_s)
    : names_(std::move(names)), capacity_(capacity), period_s_(period_s) {
  for (std::size_t i = 0; i < names_.size(); ++i) {
    if (std::find(names_.begin() + static_cast<std::ptrdiff_t>(i) + 1, names_.end(), names_[i]) !=
        names_.end()) {
      throw std::invalid_argument("recording: channel '" + names_[i] + "' is named twice");
    }
  }
  if (!(period_s > 0.0)) throw std::invalid_argument("recording: period_s must be positive");
  data_.assign(names_.size() * capacity_, 0.0);
  scratch_.assign(names_.size(), 0.0);
}

bool Recording::push(std::span<const double> row) noexcept {
  if (rows_ >= capacity_ || row.size() != names_.size()) {
    ++dropped_;
    return false;
  }
  for (std::size_t i = 0; i < row.size(); ++i) data_[i * capacity_ + rows_] = row[i];
  ++rows_;
  return true;
}

int Recording::index(std::string_view name) const {
  const auto it = std::find(names_.begin(), names_.end(), name);
  return it == names_.end() ? -1 : static_cast<int>(it - names_.begin());
}

std::span<const double> Recording::channel(std::string_view name) const {
  const int i = index(name);
  if (i < 0) throw std::invalid_argument("recording has no channel '" + std::string(name) + "'");
  return channel(static_cast<std::size_t>(i));
}

}  // namespace jointrig
