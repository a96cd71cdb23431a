#pragma once
// The error every handler throws for a client-visible failure. The server turns it into
//   {"error": {"code": ..., "message": ..., "field": ...}}
// with `status` as the HTTP status (DESIGN.md, "Interfaces"). A FieldError
// (rt_core/core/field_error.hpp) that reaches the router becomes a 400 with its field(); ApiError
// is for what has another status or code. (It keeps `field` as a member while web/http_session.cpp
// reads it so.)

#include <stdexcept>
#include <string>

namespace jointrig::web {

struct ApiError : std::runtime_error {
  ApiError(unsigned status_code, std::string error_code, const std::string& message,
           std::string error_field = {})
      : std::runtime_error(message),
        status(status_code),
        code(std::move(error_code)),
        field(std::move(error_field)) {}

  unsigned status;    ///< HTTP status, e.g. 400, 404, 409
  std::string code;   ///< stable machine-readable code, e.g. "bad_request", "not_found"
  std::string field;  ///< the offending field or parameter, if any

  static ApiError bad_request(const std::string& message, const std::string& field = {}) {
    return {400, "bad_request", message, field};
  }
  static ApiError not_found(const std::string& message) { return {404, "not_found", message}; }
  static ApiError conflict(const std::string& message) { return {409, "conflict", message}; }
};

}  // namespace jointrig::web
