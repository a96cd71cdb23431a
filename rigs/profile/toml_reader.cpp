#include "rigs/profile/toml_reader.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "rigs/profile/profile.hpp"
#include "rt_core/core/check.hpp"

namespace jointrig {

void TomlReader::fail(const std::string& key, const std::string& why) const {
  throw ProfileError(source_ + ": " + key + ": " + why, key);
}

const toml::node* TomlReader::node(const std::string& key) const {
  return root_.at_path(key).node();
}

bool TomlReader::has(const std::string& key) const {
  return node(key) != nullptr;
}

double TomlReader::number(const std::string& key) {
  read_.push_back(key);
  const toml::node* n = node(key);
  if (n == nullptr) fail(key, "missing");
  double v = 0.0;
  if (const auto* f = n->as_floating_point()) {
    v = f->get();
  } else if (const auto* i = n->as_integer()) {
    v = static_cast<double>(i->get());
  } else {
    fail(key, "must be a number");
  }
  if (!std::isfinite(v)) fail(key, "must be finite");
  return v;
}

double TomlReader::finite(const std::string& key) {
  return number(key);
}

double TomlReader::positive(const std::string& key) {
  const double v = number(key);
  if (v <= 0.0) fail(key, "must be positive (got " + format_number(v) + ")");
  return v;
}

double TomlReader::non_negative(const std::string& key) {
  const double v = number(key);
  if (v < 0.0) fail(key, "must not be negative (got " + format_number(v) + ")");
  return v;
}

double TomlReader::positive_or(const std::string& key, double fallback) {
  if (!has(key)) {
    read_.push_back(key);
    return fallback;
  }
  return positive(key);
}

double TomlReader::non_negative_or(const std::string& key, double fallback) {
  if (!has(key)) {
    read_.push_back(key);
    return fallback;
  }
  return non_negative(key);
}

bool TomlReader::boolean_or(const std::string& key, bool fallback) {
  read_.push_back(key);
  const toml::node* n = node(key);
  if (n == nullptr) return fallback;
  const auto* b = n->as_boolean();
  if (b == nullptr) fail(key, "must be true or false");
  return b->get();
}

long long TomlReader::integer_or(const std::string& key, long long fallback, long long min,
                                 long long max) {
  read_.push_back(key);
  const toml::node* n = node(key);
  if (n == nullptr) return fallback;
  const auto* i = n->as_integer();
  if (i == nullptr) fail(key, "must be an integer");
  const long long v = i->get();
  if (v < min || v > max) {
    fail(key, "must be between " + std::to_string(min) + " and " + std::to_string(max) + " (got " +
                  std::to_string(v) + ")");
  }
  return v;
}

std::string TomlReader::string(const std::string& key) {
  read_.push_back(key);
  const toml::node* n = node(key);
  if (n == nullptr) fail(key, "missing");
  const auto* s = n->as_string();
  if (s == nullptr) fail(key, "must be a string");
  return s->get();
}

std::string TomlReader::string_or(const std::string& key, const std::string& fallback) {
  if (!has(key)) {
    read_.push_back(key);
    return fallback;
  }
  return string(key);
}

void TomlReader::allow_table(const std::string& key) {
  tables_.push_back(key);
}

void TomlReader::collect_unknown(const toml::table& t, const std::string& prefix,
                                 std::vector<std::string>& out) const {
  for (const auto& [k, v] : t) {
    const std::string key =
        prefix.empty() ? std::string(k.str()) : prefix + "." + std::string(k.str());
    if (std::find(tables_.begin(), tables_.end(), key) != tables_.end()) continue;
    if (const auto* sub = v.as_table()) {
      collect_unknown(*sub, key, out);
    } else if (std::find(read_.begin(), read_.end(), key) == read_.end()) {
      out.push_back(key);
    }
  }
}

void TomlReader::finish() const {
  std::vector<std::string> unknown;
  collect_unknown(root_, "", unknown);
  if (!unknown.empty()) fail(unknown.front(), "unknown key");
}

}  // namespace jointrig
