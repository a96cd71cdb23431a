#pragma once
// The acceptance report: line-delimited JSON (NDJSON), one record per line as the battery
// produces it (battery.hpp), each line written and flushed before the battery goes on, so that an
// aborted or killed battery leaves its finished records on disk. report_schema.json (compiled
// in) is the schema of one record.

#include <boost/json/object.hpp>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include "daemon/plan/json_schema.hpp"

namespace jointrig::acceptance {

/// Appends records to a report file, one line each, flushed. Throws std::runtime_error naming
/// the file when it cannot be opened or written.
class ReportWriter {
 public:
  explicit ReportWriter(const std::filesystem::path& file);
  void write(const boost::json::object& record);
  [[nodiscard]] const std::filesystem::path& file() const { return file_; }

 private:
  std::filesystem::path file_;
  std::ofstream out_;
};

/// The records of a report file. A last line without its newline (a battery killed while it
/// wrote) is left out; any other line that is not a JSON object throws std::runtime_error naming
/// the file and line.
std::vector<boost::json::object> read_report(const std::filesystem::path& file);

/// The schema of one record (report_schema.json).
const JsonSchema& report_schema();

/// Validates every record against its kind's schema ("#/$defs/<record>") and the report's
/// shape: a header first and only there, a verdict only last. `complete`: the verdict must be
/// there. Throws SchemaError naming the record ("records[3].value") or FieldError.
void validate_report(const std::vector<boost::json::object>& records, bool complete);

}  // namespace jointrig::acceptance
