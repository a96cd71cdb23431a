#include "daemon/acceptance/recipe.hpp"

#include <openssl/evp.h>
#include <toml++/toml.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <memory>
#include <sstream>
#include <stdexcept>

#include "rt_core/controllers/controller.hpp"
#include "rt_core/core/field_error.hpp"

namespace jointrig::acceptance {

namespace json = boost::json;

namespace {

[[noreturn]] void fail(const std::string& field, const std::string& why) {
  throw FieldError(field, field + ": " + why);
}

std::string show(double v) {
  std::array<char, 48> buf{};
  std::snprintf(buf.data(), buf.size(), "%.6g", v);
  return buf.data();
}

std::string join(const std::vector<std::string>& names) {
  std::string out;
  for (const auto& n : names) out += (out.empty() ? "" : ", ") + n;
  return out;
}

std::string required_string(const toml::table& t, const std::string& key) {
  const toml::node* n = t.get(key);
  if (n == nullptr) fail(key, "missing");
  if (const auto* s = n->as_string()) {
    if (s->get().empty()) fail(key, "must not be empty");
    return s->get();
  }
  fail(key, "must be a string");
}

std::optional<double> number(const toml::table& t, const std::string& key,
                             const std::string& field) {
  const toml::node* n = t.get(key);
  if (n == nullptr) return std::nullopt;
  if (const auto* i = n->as_integer()) return static_cast<double>(i->get());
  if (const auto* f = n->as_floating_point()) {
    if (!std::isfinite(f->get())) fail(field, "must be a finite number");
    return f->get();
  }
  fail(field, "must be a number");
}

json::value to_json_value(const toml::node& n, const std::string& field) {
  if (const auto* i = n.as_integer()) return i->get();
  if (const auto* f = n.as_floating_point()) return f->get();
  if (const auto* b = n.as_boolean()) return b->get();
  if (const auto* s = n.as_string()) return json::string(s->get());
  if (const auto* a = n.as_array()) {
    json::array out;
    std::size_t k = 0;
    for (const auto& e : *a) {
      out.push_back(to_json_value(e, field + "[" + std::to_string(k++) + "]"));
    }
    return out;
  }
  fail(field, "a setting must be a number, boolean, string or array of them");
}

// check_limits() names min and max; the recipe calls them low and high.
void check_recipe_limits(const ExpectLimits& l, const std::string& field) {
  if (l.min && l.max && *l.min > *l.max) {
    fail(field + ".low", show(*l.min) + " is above high = " + show(*l.max));
  }
  try {
    check_limits(l, field);
  } catch (const FieldError& e) {
    std::string f = e.field();
    std::string msg = e.what();
    const auto rename = [](std::string& s, const std::string& from, const std::string& to) {
      for (std::size_t p = s.find(from); p != std::string::npos; p = s.find(from, p + to.size())) {
        s.replace(p, from.size(), to);
      }
    };
    for (std::string* s : {&f, &msg}) {
      rename(*s, ".min", ".low");
      rename(*s, ".max", ".high");
      rename(*s, "give min, max or both", "give low, high or both");
      rename(*s, "half of [min, max]", "half of [low, high]");
    }
    throw FieldError(f, msg);
  }
}

MeasurementLimits read_measurement(const toml::table& t, const MeasurementSpec& spec,
                                   const std::string& field) {
  for (const auto& [k, v] : t) {
    const std::string key(k.str());
    if (key != "unit" && key != "low" && key != "high" && key != "marginal") {
      fail(std::string(field).append(".").append(key),
           "unknown key (known: unit, low, high, marginal)");
    }
  }
  MeasurementLimits m;
  m.name = spec.name;
  const toml::node* u = t.get("unit");
  if (u == nullptr) fail(field + ".unit", "missing (the test measures it in '" + spec.unit + "')");
  if (u->as_string() == nullptr) fail(field + ".unit", "must be a string");
  m.unit = u->as_string()->get();
  if (m.unit != spec.unit) {
    fail(field + ".unit", "'" + m.unit + "' does not match the test's unit '" + spec.unit + "'");
  }
  m.limits.min = number(t, "low", field + ".low");
  m.limits.max = number(t, "high", field + ".high");
  m.limits.marginal = number(t, "marginal", field + ".marginal").value_or(0.0);
  check_recipe_limits(m.limits, field);
  return m;
}

RecipeTest read_test(const std::string& name, const toml::table& t, const AcceptanceTest& test) {
  const std::string field = "tests." + name;
  RecipeTest rt;
  rt.name = name;
  const std::vector<MeasurementSpec> specs = test.measurements();
  std::vector<std::string> known;
  known.reserve(specs.size());
  for (const auto& s : specs) known.push_back(s.name);
  for (const auto& [k, v] : t) {
    const std::string key(k.str());
    if (v.is_table()) {
      const auto spec = std::find_if(specs.begin(), specs.end(),
                                     [&](const MeasurementSpec& s) { return s.name == key; });
      if (spec == specs.end()) {
        std::string why = "test '";
        why.append(name).append("' has no measurement '").append(key);
        why.append("' (it measures: ").append(join(known)).append(")");
        fail(std::string(field).append(".").append(key), why);
      }
      continue;
    }
    rt.settings[key] = to_json_value(v, std::string(field).append(".").append(key));
  }
  for (const auto& s : specs) {
    const toml::table* mt = t.get_as<toml::table>(s.name);
    if (mt == nullptr) {
      fail(field + "." + s.name,
           "no limits for this measurement (every measurement of a test is judged; give a "
           "table with unit and low and/or high)");
    }
    rt.measures.push_back(read_measurement(*mt, s, field + "." + s.name));
  }
  return rt;
}

}  // namespace

std::string sha256_hex(std::string_view bytes) {
  const std::unique_ptr<EVP_MD_CTX, decltype(&EVP_MD_CTX_free)> ctx(EVP_MD_CTX_new(),
                                                                    &EVP_MD_CTX_free);
  std::array<unsigned char, EVP_MAX_MD_SIZE> md{};
  unsigned int len = 0;
  if (!ctx || EVP_DigestInit_ex(ctx.get(), EVP_sha256(), nullptr) != 1 ||
      EVP_DigestUpdate(ctx.get(), bytes.data(), bytes.size()) != 1 ||
      EVP_DigestFinal_ex(ctx.get(), md.data(), &len) != 1) {
    throw std::runtime_error("SHA-256: OpenSSL failed");
  }
  static constexpr std::string_view kHex = "0123456789abcdef";
  std::string out;
  out.reserve(2 * static_cast<std::size_t>(len));
  for (unsigned int i = 0; i < len; ++i) {
    out.push_back(kHex[md[i] >> 4U]);
    out.push_back(kHex[md[i] & 0xFU]);
  }
  return out;
}

Recipe parse_recipe(std::string_view text, const std::string& source,
                    const std::string& default_name, const TestLookup& lookup) {
  toml::table root;
  try {
    root = toml::parse(text, source);
  } catch (const toml::parse_error& e) {
    throw FieldError("--recipe", "--recipe: " + source + ":" +
                                     std::to_string(e.source().begin.line) + ": " +
                                     std::string(e.description()));
  }
  for (const auto& [k, v] : root) {
    const std::string key(k.str());
    if (key != "name" && key != "version" && key != "variant" && key != "controller" &&
        key != "tests") {
      fail(key, "unknown key (known: name, version, variant, controller, tests)");
    }
  }
  Recipe r;
  r.source = source;
  r.sha256 = sha256_hex(text);
  r.name = root.contains("name") ? required_string(root, "name") : default_name;
  if (const toml::node* v = root.get("version"); v == nullptr) {
    fail("version", "missing");
  } else if (const auto* i = v->as_integer()) {
    r.version = std::to_string(i->get());
  } else {
    r.version = required_string(root, "version");
  }
  r.variant = required_string(root, "variant");
  r.controller = required_string(root, "controller");
  const std::vector<std::string> types = controller_types();
  if (std::find(types.begin(), types.end(), r.controller) == types.end()) {
    fail("controller", "unknown controller '" + r.controller + "' (known: " + join(types) + ")");
  }
  const toml::node* tn = root.get("tests");
  if (tn == nullptr) fail("tests", "missing: a recipe lists its tests as [tests.<name>] tables");
  const toml::table* tests = tn->as_table();
  if (tests == nullptr) fail("tests", "must be a table of [tests.<name>] tables");
  // toml++ keeps keys sorted; the battery runs the tests in the order the file lists them.
  std::vector<std::pair<std::string, const toml::table*>> ordered;
  for (const auto& [k, v] : *tests) {
    const std::string name(k.str());
    const toml::table* t = v.as_table();
    if (t == nullptr) fail("tests." + name, "must be a table ([tests." + name + "])");
    ordered.emplace_back(name, t);
  }
  if (ordered.empty()) fail("tests", "no tests");
  std::stable_sort(ordered.begin(), ordered.end(), [](const auto& a, const auto& b) {
    const auto& sa = a.second->source().begin;
    const auto& sb = b.second->source().begin;
    return sa.line != sb.line ? sa.line < sb.line : sa.column < sb.column;
  });
  for (const auto& [name, t] : ordered) {
    const AcceptanceTest* test = lookup(name);
    if (test == nullptr) fail("tests." + name, "unknown test '" + name + "'");
    r.tests.push_back(read_test(name, *t, *test));
  }
  return r;
}

Recipe load_recipe(const std::filesystem::path& file, const TestLookup& lookup) {
  std::ifstream in(file, std::ios::binary);
  if (!in) throw FieldError("--recipe", file.string() + ": cannot read the recipe");
  std::stringstream text;
  text << in.rdbuf();
  if (in.bad()) throw FieldError("--recipe", file.string() + ": cannot read the recipe");
  return parse_recipe(text.str(), file.string(), file.stem().string(), lookup);
}

namespace {

void put_json(toml::table& t, const std::string& key, const json::value& v);

toml::array json_array(const json::array& a) {
  toml::array out;
  for (const auto& e : a) {
    if (e.is_int64()) {
      out.push_back(e.get_int64());
    } else if (e.is_uint64()) {
      out.push_back(static_cast<std::int64_t>(e.get_uint64()));
    } else if (e.is_double()) {
      out.push_back(e.get_double());
    } else if (e.is_bool()) {
      out.push_back(e.get_bool());
    } else if (e.is_string()) {
      out.push_back(std::string(e.get_string()));
    } else if (e.is_array()) {
      out.push_back(json_array(e.get_array()));
    }
  }
  return out;
}

void put_json(toml::table& t, const std::string& key, const json::value& v) {
  if (v.is_int64()) {
    t.insert_or_assign(key, v.get_int64());
  } else if (v.is_uint64()) {
    t.insert_or_assign(key, static_cast<std::int64_t>(v.get_uint64()));
  } else if (v.is_double()) {
    t.insert_or_assign(key, v.get_double());
  } else if (v.is_bool()) {
    t.insert_or_assign(key, v.get_bool());
  } else if (v.is_string()) {
    t.insert_or_assign(key, std::string(v.get_string()));
  } else if (v.is_array()) {
    t.insert_or_assign(key, json_array(v.get_array()));
  }
}

}  // namespace

std::string recipe_toml(const Recipe& recipe) {
  // toml++ writes its keys sorted; the tests' order is the file's, so each test is written as
  // its own document after the header.
  std::ostringstream out;
  toml::table head;
  head.insert("name", recipe.name);
  head.insert("version", recipe.version);
  head.insert("variant", recipe.variant);
  head.insert("controller", recipe.controller);
  out << head << "\n";
  for (const auto& t : recipe.tests) {
    toml::table settings;
    for (const auto& [k, v] : t.settings) put_json(settings, std::string(k), v);
    out << "\n[tests." << t.name << "]\n";
    if (!settings.empty()) out << settings << "\n";
    for (const auto& m : t.measures) {
      toml::table lt;
      lt.insert("unit", m.unit);
      if (m.limits.min) lt.insert("low", *m.limits.min);
      if (m.limits.max) lt.insert("high", *m.limits.max);
      if (m.limits.marginal > 0.0) lt.insert("marginal", m.limits.marginal);
      out << "\n[tests." << t.name << "." << m.name << "]\n" << lt << "\n";
    }
  }
  return out.str();
}

json::object recipe_json(const Recipe& recipe) {
  return {{"name", recipe.name},       {"version", recipe.version},
          {"variant", recipe.variant}, {"controller", recipe.controller},
          {"sha256", recipe.sha256},   {"source", recipe.source}};
}

}  // namespace jointrig::acceptance
