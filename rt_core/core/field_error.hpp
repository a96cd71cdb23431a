#pragma once
// The one error type for a bad value of a named field, whichever layer finds it: rt_core's
// parameter checks, plans, profiles, configuration, the analysis requests, the JSON Schema
// validator and the command line all throw it or a type derived from it, so that the API's
// {"error": {"field"}} and `jointrig --json`'s "field" are read from field(), never parsed back
// out of the message. Thrown only outside the tick (construction, loading, validation).

#include <stdexcept>
#include <string>

namespace jointrig {

class FieldError : public std::invalid_argument {
 public:
  /// what() is `message` as given (it names the field in its own words); field() is the field
  /// as its caller spells it: "controller.options.g_dm_rad_s", "reference.amplitude", "--poles",
  /// "limit", or empty when no single field is at fault.
  FieldError(std::string field, const std::string& message)
      : std::invalid_argument(message), field_(std::move(field)) {}

  [[nodiscard]] const std::string& field() const noexcept { return field_; }

 private:
  std::string field_;
};

}  // namespace jointrig
