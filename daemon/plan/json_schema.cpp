#include "daemon/plan/json_schema.hpp"

#include <algorithm>
#include <cmath>
#include <optional>

#include "rt_core/core/check.hpp"
#include "web/json_text.hpp"

namespace jointrig {

namespace json = boost::json;

namespace {

constexpr const char* kAnnotations[] = {"$schema", "$id",      "title",   "description",
                                        "default", "examples", "$comment"};
constexpr const char* kKeywords[] = {"type",     "properties",
                                     "required", "additionalProperties",
                                     "enum",     "const",
                                     "minimum",  "exclusiveMinimum",
                                     "maximum",  "exclusiveMaximum",
                                     "items",    "minItems",
                                     "maxItems", "minLength",
                                     "oneOf",    "allOf",
                                     "$ref",     "$defs"};

bool is_one_of(std::string_view k, const auto& list) {
  return std::any_of(std::begin(list), std::end(list), [&](const char* x) { return k == x; });
}

std::string join(const std::string& path, std::string_view key) {
  return path.empty() ? std::string(key) : path + "." + std::string(key);
}

std::optional<double> number(const json::value& v) {
  if (v.is_double()) return v.get_double();
  if (v.is_int64()) return static_cast<double>(v.get_int64());
  if (v.is_uint64()) return static_cast<double>(v.get_uint64());
  return std::nullopt;
}

bool has_type(const json::value& v, std::string_view type) {
  if (type == "object") return v.is_object();
  if (type == "array") return v.is_array();
  if (type == "string") return v.is_string();
  if (type == "boolean") return v.is_bool();
  if (type == "null") return v.is_null();
  if (type == "number") {
    const auto n = number(v);
    return n && std::isfinite(*n);
  }
  if (type == "integer") {
    if (v.is_int64() || v.is_uint64()) return true;
    return v.is_double() && std::isfinite(v.get_double()) &&
           v.get_double() == std::floor(v.get_double());
  }
  return false;
}

// JSON text of a value, doubles in their shortest round-trip form (0.1, not 1E-1).
std::string show(const json::value& v) {
  return v.is_double() ? format_number(v.get_double()) : json_text(v);
}

// The value(s) that a schema's "type" property admits, for oneOf discrimination.
std::vector<std::string> discriminators(const json::value& s) {
  std::vector<std::string> out;
  const auto* o = s.if_object();
  if (o == nullptr) return out;
  const auto* props = o->if_contains("properties");
  if (props == nullptr || !props->is_object()) return out;
  const auto* t = props->as_object().if_contains("type");
  if (t == nullptr || !t->is_object()) return out;
  if (const auto* c = t->as_object().if_contains("const"); c != nullptr && c->is_string()) {
    out.emplace_back(c->as_string());
  }
  if (const auto* e = t->as_object().if_contains("enum"); e != nullptr && e->is_array()) {
    for (const auto& x : e->as_array()) {
      if (x.is_string()) out.emplace_back(x.as_string());
    }
  }
  return out;
}

}  // namespace

JsonSchema::JsonSchema(json::value schema) : schema_(std::move(schema)) {
  std::vector<std::string> checked;
  check_schema(schema_, "#", checked);
}

JsonSchema::JsonSchema(json::value openapi_document, std::string root)
    : schema_(std::move(openapi_document)), root_(std::move(root)), openapi_(true) {
  std::vector<std::string> checked;
  check_schema(resolve(root_), root_, checked);
}

const json::value& JsonSchema::resolve(const std::string& ref) const {
  if (ref.rfind('#', 0) != 0) throw std::invalid_argument("schema: unsupported $ref " + ref);
  std::error_code ec;
  const json::value* v = schema_.find_pointer(ref.substr(1), ec);
  if (v == nullptr) throw std::invalid_argument("schema: unresolvable $ref " + ref);
  return *v;
}

void JsonSchema::check_schema(const json::value& s, const std::string& where,
                              std::vector<std::string>& checked_refs) const {
  if (s.is_bool()) return;
  if (!s.is_object()) throw std::invalid_argument("schema: " + where + " is not a schema");
  for (const auto& [k, v] : s.as_object()) {
    if (is_one_of(k, kAnnotations)) continue;
    if (k == "nullable" && openapi_) {
      if (!v.is_bool()) throw std::invalid_argument("schema: " + where + "/nullable: not a bool");
      continue;
    }
    if (!is_one_of(k, kKeywords)) {
      throw std::invalid_argument("schema: " + where + ": unsupported keyword '" + std::string(k) +
                                  "'");
    }
    const std::string here = where + "/" + std::string(k);
    if (k == "properties" || k == "$defs") {
      for (const auto& [name, sub] : v.as_object())
        check_schema(sub, here + "/" + std::string(name), checked_refs);
    } else if (k == "items" || k == "additionalProperties") {
      check_schema(v, here, checked_refs);
    } else if (k == "oneOf" || k == "allOf") {
      for (std::size_t i = 0; i < v.as_array().size(); ++i) {
        check_schema(v.as_array()[i], here + "/" + std::to_string(i), checked_refs);
      }
    } else if (k == "$ref") {
      const std::string ref(v.as_string());
      const json::value& target = resolve(ref);
      // A document's schemas outside the one checked (OpenAPI components) are checked where
      // they are referenced, once each.
      if (std::find(checked_refs.begin(), checked_refs.end(), ref) == checked_refs.end()) {
        checked_refs.push_back(ref);
        check_schema(target, ref, checked_refs);
      }
    }
  }
}

void JsonSchema::validate(const json::value& instance) const {
  validate(resolve(root_), instance, "");
}

void JsonSchema::validate(const json::value& s, const json::value& v,
                          const std::string& path) const {
  if (s.is_bool()) {
    if (!s.get_bool()) throw SchemaError(path, "is not allowed");
    return;
  }
  const json::object& o = s.as_object();
  if (openapi_ && v.is_null()) {
    if (const auto* n = o.if_contains("nullable"); n != nullptr && n->is_bool() && n->get_bool()) {
      return;
    }
  }
  if (const auto* ref = o.if_contains("$ref")) {
    validate(resolve(std::string(ref->as_string())), v, path);
  }
  if (const auto* t = o.if_contains("type")) {
    std::vector<std::string> types;
    if (t->is_string()) {
      types.emplace_back(t->as_string());
    } else {
      for (const auto& x : t->as_array()) types.emplace_back(x.as_string());
    }
    const bool ok = std::any_of(types.begin(), types.end(),
                                [&](const std::string& ty) { return has_type(v, ty); });
    if (!ok) {
      std::string names;
      for (const auto& ty : types) names += (names.empty() ? "" : " or ") + ty;
      const bool non_finite = std::find(types.begin(), types.end(), "number") != types.end() &&
                              number(v) && !std::isfinite(*number(v));
      throw SchemaError(path, non_finite ? "must be a finite number"
                                         : "must be " + names + " (got " + show(v) + ")");
    }
  }
  if (const auto* c = o.if_contains("const"); c != nullptr && *c != v) {
    throw SchemaError(path, "must be " + show(*c) + " (got " + show(v) + ")");
  }
  if (const auto* e = o.if_contains("enum")) {
    const auto& options = e->as_array();
    if (std::find(options.begin(), options.end(), v) == options.end()) {
      std::string names;
      for (const auto& x : options) names += (names.empty() ? "" : ", ") + show(x);
      throw SchemaError(path, "must be one of " + names + " (got " + show(v) + ")");
    }
  }
  if (const auto n = number(v)) {
    struct Bound {
      const char* key;
      const char* text;
      bool (*ok)(double, double);
    };
    static constexpr Bound kBounds[] = {
        {"minimum", ">=", [](double x, double b) { return x >= b; }},
        {"exclusiveMinimum", ">", [](double x, double b) { return x > b; }},
        {"maximum", "<=", [](double x, double b) { return x <= b; }},
        {"exclusiveMaximum", "<", [](double x, double b) { return x < b; }},
    };
    for (const auto& b : kBounds) {
      const auto* limit = o.if_contains(b.key);
      if (limit == nullptr) continue;
      if (!b.ok(*n, *number(*limit))) {
        throw SchemaError(
            path, std::string("must be ") + b.text + " " + show(*limit) + " (got " + show(v) + ")");
      }
    }
  }
  if (const auto* obj = v.if_object()) {
    if (const auto* req = o.if_contains("required")) {
      for (const auto& r : req->as_array()) {
        if (!obj->contains(r.as_string())) throw SchemaError(join(path, r.as_string()), "missing");
      }
    }
    const json::object* props = nullptr;
    if (const auto* p = o.if_contains("properties")) props = &p->as_object();
    const json::value* additional = o.if_contains("additionalProperties");
    for (const auto& [k, x] : *obj) {
      if (props != nullptr) {
        if (const auto* sub = props->if_contains(k)) {
          validate(*sub, x, join(path, k));
          continue;
        }
      }
      if (additional != nullptr) {
        if (additional->is_bool() && !additional->get_bool()) {
          std::string known;
          if (props != nullptr) {
            for (const auto& [name, sub] : *props)
              known += (known.empty() ? "" : ", ") + std::string(name);
          }
          throw SchemaError(join(path, k), "unknown field (known: " + known + ")");
        }
        validate(*additional, x, join(path, k));
      }
    }
  }
  if (const auto* str = v.if_string()) {
    if (const auto* m = o.if_contains("minLength")) {
      // Characters, not bytes: UTF-8 continuation bytes do not count.
      const auto chars =
          static_cast<std::size_t>(std::count_if(str->begin(), str->end(), [](char c) {
            return (static_cast<unsigned char>(c) & 0xC0) != 0x80;
          }));
      if (chars < m->to_number<std::size_t>()) {
        throw SchemaError(path, "needs at least " + show(*m) + " characters");
      }
    }
  }
  if (const auto* all = o.if_contains("allOf")) {
    for (const auto& alt : all->as_array()) validate(alt, v, path);
  }
  if (const auto* arr = v.if_array()) {
    if (const auto* m = o.if_contains("minItems");
        m != nullptr && arr->size() < m->to_number<std::size_t>()) {
      throw SchemaError(path, "needs at least " + show(*m) + " items");
    }
    if (const auto* m = o.if_contains("maxItems");
        m != nullptr && arr->size() > m->to_number<std::size_t>()) {
      throw SchemaError(path, "allows at most " + show(*m) + " items");
    }
    if (const auto* items = o.if_contains("items")) {
      for (std::size_t i = 0; i < arr->size(); ++i) {
        validate(*items, (*arr)[i], path + "[" + std::to_string(i) + "]");
      }
    }
  }
  if (const auto* one = o.if_contains("oneOf")) {
    const auto& alternatives = one->as_array();
    // The discriminator: an object's "type" member names its alternative.
    const json::value* tag = nullptr;
    if (const auto* obj = v.if_object()) tag = obj->if_contains("type");
    if (tag != nullptr && tag->is_string()) {
      std::string known;
      for (const auto& alt : alternatives) {
        const auto names = discriminators(alt);
        for (const auto& n : names) known += (known.empty() ? "" : ", ") + n;
        if (std::find(names.begin(), names.end(), std::string(tag->as_string())) != names.end()) {
          validate(alt, v, path);
          return;
        }
      }
      if (!known.empty()) {
        throw SchemaError(join(path, "type"),
                          "unknown type " + show(*tag) + " (known: " + known + ")");
      }
    }
    int matches = 0;
    std::string first_error;
    for (const auto& alt : alternatives) {
      try {
        validate(alt, v, path);
        ++matches;
      } catch (const SchemaError& e) {
        if (first_error.empty()) first_error = e.what();
      }
    }
    if (matches == 0)
      throw SchemaError(path, "matches none of the alternatives (" + first_error + ")");
    if (matches > 1) throw SchemaError(path, "matches more than one alternative");
  }
}

}  // namespace jointrig
