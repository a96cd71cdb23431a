#pragma once
// Typed errors of the store and the scheduler; the HTTP layer maps them to 404 and 409.

#include <stdexcept>

namespace jointrig::db {

/// The id names nothing (HTTP 404).
class NotFound : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// The request is valid but not in the current state (HTTP 409): cancelling a finished
/// experiment, moving one that is not queued, ...
class Conflict : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

}  // namespace jointrig::db
