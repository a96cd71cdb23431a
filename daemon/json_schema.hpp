#pragma once
// A validator for the subset of JSON Schema (draft 2020-12) that the plan schema uses, driven
// entirely by the schema document:
//   type (a name or an array of names: object, array, string, number, integer, boolean, null),
//   properties, required, additionalProperties (false or a schema), enum, const,
//   minimum, exclusiveMinimum, maximum, exclusiveMaximum, items, minItems, maxItems,
//   oneOf, and $ref to "#/$defs/<name>".
// Annotations ($schema, $id, title, description, default, examples, $comment) are ignored; any
// other keyword makes the schema invalid (rather than silently unchecked).
//
// "number" accepts only finite values. oneOf reports, for an object with a string "type"
// member, the errors of the alternative whose "type" it names (the discriminator), so that an
// error points at the offending field rather than at the whole union.

#include <boost/json.hpp>
#include <stdexcept>
#include <string>

namespace jointrig {

/// A violation: path is the dotted field path ("reference.amplitude", "points[2].Ke_Nm_rad"),
/// what() is "<path>: <message>".
class SchemaError : public std::invalid_argument {
 public:
  SchemaError(std::string path, const std::string& message)
      : std::invalid_argument((path.empty() ? std::string("plan") : path) + ": " + message),
        path_(std::move(path)) {}
  [[nodiscard]] const std::string& path() const { return path_; }

 private:
  std::string path_;
};

class JsonSchema {
 public:
  /// Throws std::invalid_argument if the document uses keywords outside the subset or has
  /// unresolvable references.
  explicit JsonSchema(boost::json::value schema);

  /// Throws SchemaError for the first violation found.
  void validate(const boost::json::value& instance) const;

  [[nodiscard]] const boost::json::value& document() const { return schema_; }
  /// The sub-schema at a "#/..." JSON pointer.
  [[nodiscard]] const boost::json::value& resolve(const std::string& ref) const;

 private:
  void check_schema(const boost::json::value& s, const std::string& where) const;
  void validate(const boost::json::value& s, const boost::json::value& v,
                const std::string& path) const;

  boost::json::value schema_;
};

}  // namespace jointrig
