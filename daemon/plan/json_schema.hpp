#pragma once
// A validator for the subset of JSON Schema (draft 2020-12) that the plan schema uses, driven
// entirely by the schema document:
//   type (a name or an array of names: object, array, string, number, integer, boolean, null),
//   properties, required, additionalProperties (false or a schema), enum, const,
//   minimum, exclusiveMinimum, maximum, exclusiveMaximum, items, minItems, maxItems, minLength,
//   oneOf, allOf, and $ref to a "#/..." pointer ("#/$defs/<name>", or in an OpenAPI document
//   "#/components/schemas/<name>").
// An OpenAPI 3.0 schema (the second constructor) may also say `nullable: true`: null is then
// valid whatever the other keywords say.
// Annotations ($schema, $id, title, description, default, examples, $comment) are ignored; any
// other keyword makes the schema invalid (rather than silently unchecked).
//
// "number" accepts only finite values. oneOf reports, for an object with a string "type"
// member, the errors of the alternative whose "type" it names (the discriminator), so that an
// error points at the offending field rather than at the whole union.

#include <boost/json.hpp>
#include <stdexcept>
#include <string>
#include <vector>

#include "rt_core/core/field_error.hpp"

namespace jointrig {

/// A violation: path is the dotted field path ("reference.amplitude", "points[2].Ke_Nm_rad"),
/// what() is "<path>: <message>".
/// field() is that path too ("" for the whole document).
class SchemaError : public FieldError {
 public:
  SchemaError(const std::string& path, const std::string& message)
      : FieldError(path, (path.empty() ? std::string("plan") : path) + ": " + message) {}
  [[nodiscard]] const std::string& path() const { return field(); }
};

class JsonSchema {
 public:
  /// Throws std::invalid_argument if the document uses keywords outside the subset or has
  /// unresolvable references.
  explicit JsonSchema(boost::json::value schema);
  /// The schema at the "#/..." pointer `root` of an OpenAPI 3.0 document (a response's schema,
  /// "#/paths/~1api~1v1~1health/get/responses/200/content/application~1json/schema", or a
  /// component); its $refs resolve in the whole document. Throws std::invalid_argument as above
  /// for that schema and every schema it references.
  JsonSchema(boost::json::value openapi_document, std::string root);

  /// Throws SchemaError for the first violation found.
  void validate(const boost::json::value& instance) const;

  [[nodiscard]] const boost::json::value& document() const { return schema_; }
  /// The sub-schema at a "#/..." JSON pointer.
  [[nodiscard]] const boost::json::value& resolve(const std::string& ref) const;

 private:
  void check_schema(const boost::json::value& s, const std::string& where,
                    std::vector<std::string>& checked_refs) const;
  void validate(const boost::json::value& s, const boost::json::value& v,
                const std::string& path) const;

  boost::json::value schema_;
  std::string root_ = "#";  ///< where in schema_ the schema validated against is
  bool openapi_ = false;    ///< the OpenAPI 3.0 dialect: `nullable`
};

}  // namespace jointrig
