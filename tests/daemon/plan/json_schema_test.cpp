#include "daemon/plan/json_schema.hpp"

#include <gtest/gtest.h>

namespace jointrig {
namespace {

namespace json = boost::json;

// A small schema exercising every supported keyword.
const char* kSchema = R"({
  "$schema": "https://json-schema.org/draft/2020-12/schema",
  "type": "object",
  "required": ["kind", "size"],
  "additionalProperties": false,
  "properties": {
    "kind": {"enum": ["a", "b"]},
    "size": {"type": "number", "exclusiveMinimum": 0, "maximum": 10},
    "count": {"type": "integer", "minimum": 1},
    "tags": {"type": "array", "items": {"type": "string"}, "minItems": 1, "maxItems": 2},
    "free": {"type": "object", "additionalProperties": {"type": "number"}},
    "shape": {"$ref": "#/$defs/shape"},
    "flag": {"type": ["boolean", "null"]}
  },
  "$defs": {
    "shape": {"oneOf": [
      {"type": "object", "required": ["type", "r"], "additionalProperties": false,
       "properties": {"type": {"const": "circle"}, "r": {"type": "number", "minimum": 0}}},
      {"type": "object", "required": ["type", "w"], "additionalProperties": false,
       "properties": {"type": {"const": "box"}, "w": {"type": "number"}}}
    ]}
  }
})";

std::string error_of(const std::string& instance) {
  const JsonSchema s(json::parse(kSchema));
  try {
    s.validate(json::parse(instance));
  } catch (const SchemaError& e) {
    return e.what();
  }
  return "valid";
}

TEST(JsonSchema, AcceptsAValidDocument) {
  EXPECT_EQ(error_of(R"({"kind": "a", "size": 2.5, "count": 3, "tags": ["x"],
                         "free": {"p": 1}, "shape": {"type": "box", "w": 2}, "flag": null})"),
            "valid");
}

TEST(JsonSchema, NamesTheFieldOfEachViolation) {
  EXPECT_EQ(error_of(R"({"kind": "a"})"), "size: missing");
  EXPECT_EQ(error_of(R"({"kind": "c", "size": 1})"), R"(kind: must be one of "a", "b" (got "c"))");
  EXPECT_EQ(error_of(R"({"kind": "a", "size": 0})"), "size: must be > 0 (got 0)");
  EXPECT_EQ(error_of(R"({"kind": "a", "size": 11})"), "size: must be <= 10 (got 11)");
  EXPECT_EQ(error_of(R"({"kind": "a", "size": "big"})"), R"(size: must be number (got "big"))");
  EXPECT_EQ(error_of(R"({"kind": "a", "size": 1, "count": 1.5})"),
            "count: must be integer (got 1.5)");
  EXPECT_EQ(error_of(R"({"kind": "a", "size": 1, "tags": [1]})"),
            "tags[0]: must be string (got 1)");
  EXPECT_EQ(error_of(R"({"kind": "a", "size": 1, "tags": []})"), "tags: needs at least 1 items");
  EXPECT_EQ(error_of(R"({"kind": "a", "size": 1, "free": {"p": true}})"),
            "free.p: must be number (got true)");
  EXPECT_EQ(error_of(R"({"kind": "a", "size": 1, "flag": 3})"),
            "flag: must be boolean or null (got 3)");
  EXPECT_NE(error_of(R"({"kind": "a", "size": 1, "extra": 1})").find("extra: unknown field"),
            std::string::npos);
}

TEST(JsonSchema, NonFiniteNumbersAreRejected) {
  // 1e999 overflows to infinity when parsed.
  EXPECT_EQ(error_of(R"({"kind": "a", "size": 1e999})"), "size: must be a finite number");
}

TEST(JsonSchema, OneOfReportsTheAlternativeNamedByType) {
  EXPECT_EQ(error_of(R"({"kind": "a", "size": 1, "shape": {"type": "circle", "r": -1}})"),
            "shape.r: must be >= 0 (got -1)");
  EXPECT_EQ(error_of(R"({"kind": "a", "size": 1, "shape": {"type": "box", "r": 1}})"),
            "shape.w: missing");
  EXPECT_NE(error_of(R"({"kind": "a", "size": 1, "shape": {"type": "box", "w": 1, "r": 1}})")
                .find("shape.r: unknown field (known: type, w)"),
            std::string::npos);
  EXPECT_EQ(error_of(R"({"kind": "a", "size": 1, "shape": {"type": "blob"}})"),
            R"(shape.type: unknown type "blob" (known: circle, box))");
}

// An OpenAPI 3.0 document: a response's schema by its pointer, $ref into components (checked
// where referenced), nullable, allOf and minLength.
const char* kOpenApi = R"({
  "openapi": "3.0.3",
  "paths": {"/x": {"get": {"responses": {"200": {"content": {"application/json": {"schema": {
    "type": "object", "required": ["item", "maybe"],
    "properties": {
      "item": {"$ref": "#/components/schemas/Item"},
      "maybe": {"allOf": [{"$ref": "#/components/schemas/Item"}], "nullable": true}
    }}}}}}}}},
  "components": {"schemas": {"Item": {
    "type": "object", "required": ["name"], "additionalProperties": false,
    "properties": {"name": {"type": "string", "minLength": 2},
                   "note": {"type": "string", "nullable": true}}}}}
})";
constexpr const char* kResponse = "#/paths/~1x/get/responses/200/content/application~1json/schema";

std::string openapi_error_of(const std::string& instance) {
  const JsonSchema s(json::parse(kOpenApi), kResponse);
  try {
    s.validate(json::parse(instance));
  } catch (const SchemaError& e) {
    return e.what();
  }
  return "valid";
}

TEST(JsonSchema, OpenApiResponseSchemasResolveComponentsAndNullable) {
  EXPECT_EQ(openapi_error_of(R"({"item": {"name": "ab"}, "maybe": null})"), "valid");
  EXPECT_EQ(openapi_error_of(R"({"item": {"name": "ab", "note": null}, "maybe": {"name": "cd"}})"),
            "valid");
  EXPECT_EQ(openapi_error_of(R"({"item": null, "maybe": null})"),
            "item: must be object (got null)");
  EXPECT_EQ(openapi_error_of(R"({"item": {"name": "a"}, "maybe": null})"),
            "item.name: needs at least 2 characters");
  EXPECT_EQ(openapi_error_of(R"({"item": {"name": "\u00e9\u00e9"}, "maybe": null})"), "valid");
  EXPECT_EQ(openapi_error_of(R"({"item": {"name": "ab"}, "maybe": {"name": "ab", "x": 1}})"),
            "maybe.x: unknown field (known: name, note)");
  EXPECT_NE(openapi_error_of(R"([{"name": "ab"}])"), "valid");
  // nullable is OpenAPI's: a plain JSON Schema does not know it.
  EXPECT_THROW(JsonSchema(json::parse(R"({"type": "string", "nullable": true})")),
               std::invalid_argument);
  // A referenced component is checked like the schema itself.
  json::value broken = json::parse(kOpenApi);
  broken.at_pointer("/components/schemas/Item").as_object()["pattern"] = "^a";
  EXPECT_THROW(JsonSchema(broken, kResponse), std::invalid_argument);
}

TEST(JsonSchema, RejectsUnsupportedKeywordsAndDanglingReferences) {
  EXPECT_THROW(JsonSchema(json::parse(R"({"type": "string", "pattern": "^a"})")),
               std::invalid_argument);
  EXPECT_THROW(JsonSchema(json::parse(R"({"$ref": "#/$defs/missing"})")), std::invalid_argument);
}

}  // namespace
}  // namespace jointrig
