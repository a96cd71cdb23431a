#pragma once
// Parameter checks for constructors and loaders (never for the tick): they throw
// std::invalid_argument with the offending field's name.

#include <cmath>
#include <stdexcept>
#include <string>

namespace jointrig {

inline void require_positive(const std::string& field, double value) {
  if (!std::isfinite(value) || value <= 0.0) {
    throw std::invalid_argument(field + " must be positive and finite (got " +
                                std::to_string(value) + ")");
  }
}

inline void require_non_negative(const std::string& field, double value) {
  if (!std::isfinite(value) || value < 0.0) {
    throw std::invalid_argument(field + " must be non-negative and finite (got " +
                                std::to_string(value) + ")");
  }
}

inline void require_finite(const std::string& field, double value) {
  if (!std::isfinite(value)) throw std::invalid_argument(field + " must be finite");
}

}  // namespace jointrig
