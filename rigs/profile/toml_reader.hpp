#pragma once
// Strict reading of a TOML table: every key read is remembered, and finish() rejects the rest.
// Errors name the file and the dotted key.

#include <toml++/toml.h>

#include <string>
#include <vector>

namespace jointrig {

class TomlReader {
 public:
  TomlReader(const toml::table& root, std::string source)
      : root_(root), source_(std::move(source)) {}

  [[nodiscard]] double positive(const std::string& key);
  [[nodiscard]] double non_negative(const std::string& key);
  [[nodiscard]] double finite(const std::string& key);
  [[nodiscard]] double positive_or(const std::string& key, double fallback);
  [[nodiscard]] double non_negative_or(const std::string& key, double fallback);
  [[nodiscard]] bool boolean_or(const std::string& key, bool fallback);
  /// An integer (a TOML integer, not a float) in [min, max], or `fallback` when absent.
  [[nodiscard]] long long integer_or(const std::string& key, long long fallback, long long min,
                                     long long max);
  [[nodiscard]] std::string string(const std::string& key);
  [[nodiscard]] std::string string_or(const std::string& key, const std::string& fallback);
  [[nodiscard]] bool has(const std::string& key) const;
  /// Marks a whole table as known (its keys are checked by someone else).
  void allow_table(const std::string& key);

  /// Throws for any key of the document that was never read.
  void finish() const;

  [[noreturn]] void fail(const std::string& key, const std::string& why) const;

 private:
  [[nodiscard]] const toml::node* node(const std::string& key) const;
  [[nodiscard]] double number(const std::string& key);
  void collect_unknown(const toml::table& t, const std::string& prefix,
                       std::vector<std::string>& out) const;

  const toml::table& root_;
  std::string source_;
  std::vector<std::string> read_;
  std::vector<std::string> tables_;
};

}  // namespace jointrig
