#pragma once
// Parameter checks for constructors and loaders (never for the tick): they throw FieldError
// with the offending field's name.

#include <array>
#include <charconv>
#include <cmath>
#include <stdexcept>
#include <string>

#include "rt_core/core/field_error.hpp"

namespace jointrig {

/// A number as an error message shows it: the shortest form that reads back to the same double
/// ("-1e-07", "2592", "0.1552", "nan", "inf"), never std::to_string's fixed six decimals.
inline std::string format_number(double value) {
  std::array<char, 32> buf{};
  const auto [end, ec] = std::to_chars(buf.data(), buf.data() + buf.size(), value);
  return ec == std::errc() ? std::string(buf.data(), end) : std::string("?");
}

inline void require_positive(const std::string& field, double value) {
  if (!std::isfinite(value) || value <= 0.0) {
    throw FieldError(field,
                     field + " must be positive and finite (got " + format_number(value) + ")");
  }
}

inline void require_non_negative(const std::string& field, double value) {
  if (!std::isfinite(value) || value < 0.0) {
    throw FieldError(field,
                     field + " must be non-negative and finite (got " + format_number(value) + ")");
  }
}

inline void require_finite(const std::string& field, double value) {
  if (!std::isfinite(value)) throw FieldError(field, field + " must be finite");
}

}  // namespace jointrig
