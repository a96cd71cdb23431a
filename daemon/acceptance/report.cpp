#include "daemon/acceptance/report.hpp"

#include <boost/json.hpp>
#include <map>
#include <memory>
#include <sstream>
#include <stdexcept>

#include "daemon/acceptance_report_schema_embedded.hpp"
#include "rt_core/core/field_error.hpp"
#include "web/json_text.hpp"

namespace jointrig::acceptance {

namespace json = boost::json;

ReportWriter::ReportWriter(const std::filesystem::path& file)
    : file_(file), out_(file, std::ios::binary | std::ios::trunc) {
  if (!out_) throw std::runtime_error(file.string() + ": cannot open the report for writing");
}

void ReportWriter::write(const json::object& record) {
  out_ << json_text(record) << '\n';
  out_.flush();
  if (!out_) throw std::runtime_error(file_.string() + ": cannot write the report");
}

std::vector<json::object> read_report(const std::filesystem::path& file) {
  std::ifstream in(file, std::ios::binary);
  if (!in) throw std::runtime_error(file.string() + ": cannot read the report");
  std::stringstream text;
  text << in.rdbuf();
  const std::string all = text.str();
  std::vector<json::object> records;
  std::size_t start = 0;
  std::size_t line = 1;
  while (start < all.size()) {
    const std::size_t end = all.find('\n', start);
    if (end == std::string::npos) break;  // a torn last line: the battery was killed writing it
    boost::system::error_code ec;
    json::value v = json::parse(std::string_view(all).substr(start, end - start), ec);
    if (ec || !v.is_object()) {
      throw std::runtime_error(file.string() + ":" + std::to_string(line) + ": not a JSON object");
    }
    records.push_back(std::move(v.as_object()));
    start = end + 1;
    ++line;
  }
  return records;
}

const JsonSchema& report_schema() {
  static const JsonSchema s(json::parse(kAcceptanceReportSchemaJson));
  return s;
}

void validate_report(const std::vector<json::object>& records, bool complete) {
  // One validator per record kind, for errors that name the field (oneOf would only say that no
  // alternative matched).
  static const std::map<std::string, std::unique_ptr<JsonSchema>> kinds = [] {
    std::map<std::string, std::unique_ptr<JsonSchema>> m;
    for (const char* k : {"header", "measurement", "test", "test_error", "verdict"}) {
      m.emplace(
          k, std::make_unique<JsonSchema>(report_schema().document(), std::string("#/$defs/") + k));
    }
    return m;
  }();
  if (records.empty()) throw FieldError("records", "records: the report is empty");
  for (std::size_t i = 0; i < records.size(); ++i) {
    const std::string at = "records[" + std::to_string(i) + "]";
    const auto* kind = records[i].if_contains("record");
    if (kind == nullptr || !kind->is_string()) {
      throw FieldError(at + ".record", at + ".record: missing or not a string");
    }
    const auto it = kinds.find(std::string(kind->as_string()));
    if (it == kinds.end()) {
      throw FieldError(at + ".record",
                       at + ".record: unknown record '" + std::string(kind->as_string()) + "'");
    }
    try {
      it->second->validate(records[i]);
    } catch (const SchemaError& e) {
      const std::string what = e.what();
      const std::size_t colon = what.find(": ");
      throw SchemaError(e.path().empty() ? at : at + "." + e.path(),
                        colon == std::string::npos ? what : what.substr(colon + 2));
    }
    const bool header = it->first == "header";
    const bool verdict = it->first == "verdict";
    if (header != (i == 0)) {
      throw FieldError(at + ".record", at + ".record: the header is the first record, and only it");
    }
    if (verdict && i + 1 != records.size()) {
      throw FieldError(at + ".record", at + ".record: the verdict is the last record");
    }
  }
  if (complete && records.back().at("record").as_string() != "verdict") {
    throw FieldError("records", "records: no verdict (the battery did not finish)");
  }
}

}  // namespace jointrig::acceptance
