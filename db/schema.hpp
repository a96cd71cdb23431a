#pragma once
// Versioned schema. `schema_version` holds one row per applied migration; migrate() applies the
// missing steps in ascending order, each in its own transaction with its version row, so a crash
// mid-upgrade leaves the database at the last completed version. A database newer than the
// migrations known to this build is refused.

#include <SQLiteCpp/Database.h>

#include <span>
#include <string_view>

namespace jointrig::db {

struct Migration {
  int version;           ///< 1, 2, 3, ... without gaps
  std::string_view sql;  ///< one or more statements
};

/// The migrations of this build, in order.
std::span<const Migration> migrations();

/// The highest applied version (0 for an empty database).
int schema_version(SQLite::Database& db);

/// Applies the steps of `steps` above the current version. Returns the new version. Throws
/// std::runtime_error if the database is newer than the last step, or if `steps` are not
/// numbered 1, 2, 3, ...
int migrate(SQLite::Database& db, std::span<const Migration> steps = migrations());

}  // namespace jointrig::db
