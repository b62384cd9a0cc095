// A small JSON Schema validator for the subset that schema/api uses, so the
// API tests can check real responses against the OpenAPI document without a
// new dependency.
//
// Keywords checked: type (a name or a list, "integer" for whole numbers),
// nullable (OpenAPI 3.0), properties, required, additionalProperties (a
// boolean or a schema), items, enum, const, minimum, maximum, minItems,
// maxItems, minLength, maxLength, pattern (ECMAScript, as std::regex reads
// it), oneOf (exactly one), anyOf, allOf, and $ref to "#/..." JSON Pointers
// within the root document. Annotations (description, title, example(s),
// format, default, $schema, $id, deprecated, readOnly, writeOnly) are ignored.
// Any other keyword is a usage error (std::invalid_argument), so that a schema
// never silently relies on a rule that nothing checks.
//
// Thread-compatible: a const validator may be used from several threads.
#ifndef ANCHORING_TESTING_JSON_SCHEMA_H_
#define ANCHORING_TESTING_JSON_SCHEMA_H_

#include <nlohmann/json.hpp>
#include <string>
#include <vector>

namespace anchoring::testing {

class JsonSchemaValidator {
 public:
  /// `root` is the document that "$ref": "#/..." resolves in (the OpenAPI
  /// document, or a standalone schema).
  explicit JsonSchemaValidator(nlohmann::json root);

  /// The violations of `schema` by `value`, each "<JSON Pointer in value>: why";
  /// empty when `value` is valid. Throws std::invalid_argument for a schema
  /// that uses an unsupported keyword or an unresolvable $ref.
  std::vector<std::string> Validate(const nlohmann::json& value, const nlohmann::json& schema) const;
  /// The same, against the schema the root's JSON Pointer `pointer` names
  /// ("/components/schemas/Anchor").
  std::vector<std::string> ValidateAt(const nlohmann::json& value, const std::string& pointer) const;

  /// Throws std::invalid_argument when `schema`, or any schema inside it
  /// (properties, items, additionalProperties, oneOf/anyOf/allOf, $ref
  /// targets), uses an unsupported keyword or a $ref that does not resolve.
  void CheckSchema(const nlohmann::json& schema) const;

  const nlohmann::json& root() const { return root_; }

 private:
  void Check(const nlohmann::json& value, const nlohmann::json& schema, const std::string& where, int depth,
             std::vector<std::string>& errors) const;
  const nlohmann::json& Resolve(const std::string& ref) const;
  void CheckSchema(const nlohmann::json& schema, const std::string& where, int depth) const;

  nlohmann::json root_;
};

/// The errors joined one per line, for test failure messages.
std::string JoinErrors(const std::vector<std::string>& errors);

}  // namespace anchoring::testing

#endif  // ANCHORING_TESTING_JSON_SCHEMA_H_
