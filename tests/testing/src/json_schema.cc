#include "anchoring/testing/json_schema.h"

#include <cmath>
#include <regex>
#include <set>
#include <stdexcept>

namespace anchoring::testing {

namespace {

using nlohmann::json;

const std::set<std::string>& Annotations() {
  static const std::set<std::string> kAnnotations = {"description", "title",      "example", "examples",
                                                     "format",      "default",    "$schema", "$id",
                                                     "deprecated",  "readOnly",   "writeOnly", "$comment"};
  return kAnnotations;
}

const std::set<std::string>& Keywords() {
  static const std::set<std::string> kKeywords = {
      "type",      "nullable", "properties", "required",  "additionalProperties", "items", "enum",
      "const",     "minimum",  "maximum",    "minItems",  "maxItems",             "minLength", "maxLength",
      "pattern",   "oneOf",    "anyOf",      "allOf",     "$ref"};
  return kKeywords;
}

bool HasType(const json& value, const std::string& type) {
  if (type == "null") return value.is_null();
  if (type == "boolean") return value.is_boolean();
  if (type == "object") return value.is_object();
  if (type == "array") return value.is_array();
  if (type == "string") return value.is_string();
  if (type == "number") return value.is_number();
  if (type == "integer") {
    if (value.is_number_integer()) return true;
    if (!value.is_number_float()) return false;
    const double d = value.get<double>();
    return std::isfinite(d) && std::floor(d) == d;
  }
  throw std::invalid_argument("unknown JSON Schema type '" + type + "'");
}

std::string Escape(const std::string& key) {
  std::string out;
  for (char c : key) out += c == '~' ? "~0" : c == '/' ? "~1" : std::string(1, c);
  return out;
}

std::string Shown(const json& value) {
  std::string text = value.dump();
  return text.size() > 80 ? text.substr(0, 77) + "..." : text;
}

// The number of code points, for minLength/maxLength.
std::size_t CodePoints(const std::string& text) {
  std::size_t n = 0;
  for (unsigned char c : text) n += (c & 0xC0) != 0x80;
  return n;
}

}  // namespace

JsonSchemaValidator::JsonSchemaValidator(json root) : root_(std::move(root)) {}

std::vector<std::string> JsonSchemaValidator::Validate(const json& value, const json& schema) const {
  std::vector<std::string> errors;
  Check(value, schema, "", 0, errors);
  return errors;
}

std::vector<std::string> JsonSchemaValidator::ValidateAt(const json& value, const std::string& pointer) const {
  return Validate(value, Resolve("#" + pointer));
}

const json& JsonSchemaValidator::Resolve(const std::string& ref) const {
  if (ref.rfind("#", 0) != 0) throw std::invalid_argument("$ref '" + ref + "' is not within the document ('#/...')");
  try {
    const json& target = root_.at(json::json_pointer(ref.substr(1)));
    return target;
  } catch (const json::exception&) {
    throw std::invalid_argument("$ref '" + ref + "' does not resolve in the document");
  }
}

void JsonSchemaValidator::Check(const json& value, const json& schema, const std::string& where, int depth,
                                std::vector<std::string>& errors) const {
  if (depth > 64) throw std::invalid_argument("schema nesting (or a $ref cycle) deeper than 64 at " + where);
  if (schema.is_boolean()) {
    if (!schema.get<bool>()) errors.push_back(where + ": no value is allowed here");
    return;
  }
  if (!schema.is_object()) throw std::invalid_argument("a schema must be an object or a boolean at " + where);
  for (const auto& [keyword, _] : schema.items())
    if (!Keywords().count(keyword) && !Annotations().count(keyword))
      throw std::invalid_argument("unsupported JSON Schema keyword '" + keyword + "' at " + where);
  auto fail = [&](const std::string& why) { errors.push_back((where.empty() ? "/" : where) + ": " + why); };

  if (schema.contains("$ref")) {
    Check(value, Resolve(schema["$ref"].get<std::string>()), where, depth + 1, errors);
  }
  const bool nullable = schema.value("nullable", false);
  if (nullable && value.is_null()) return;
  if (schema.contains("type")) {
    const json& type = schema["type"];
    bool ok = false;
    std::string names;
    for (const json& t : type.is_array() ? type : json::array({type})) {
      ok |= HasType(value, t.get<std::string>());
      names += (names.empty() ? "" : " or ") + t.get<std::string>();
    }
    if (!ok) {
      fail("is " + Shown(value) + ", not " + names);
      return;  // the other keywords would only repeat this
    }
  }
  if (schema.contains("enum")) {
    bool found = false;
    for (const json& option : schema["enum"]) found |= option == value;
    if (!found) fail(Shown(value) + " is not one of " + Shown(schema["enum"]));
  }
  if (schema.contains("const") && schema["const"] != value) fail(Shown(value) + " is not " + Shown(schema["const"]));
  if (value.is_number()) {
    const double d = value.get<double>();
    if (schema.contains("minimum") && d < schema["minimum"].get<double>())
      fail(Shown(value) + " is below the minimum " + Shown(schema["minimum"]));
    if (schema.contains("maximum") && d > schema["maximum"].get<double>())
      fail(Shown(value) + " is above the maximum " + Shown(schema["maximum"]));
  }
  if (value.is_string()) {
    const std::string& s = value.get_ref<const std::string&>();
    if (schema.contains("minLength") && CodePoints(s) < schema["minLength"].get<std::size_t>())
      fail(Shown(value) + " is shorter than " + Shown(schema["minLength"]));
    if (schema.contains("maxLength") && CodePoints(s) > schema["maxLength"].get<std::size_t>())
      fail(Shown(value) + " is longer than " + Shown(schema["maxLength"]));
    if (schema.contains("pattern") && !std::regex_search(s, std::regex(schema["pattern"].get<std::string>())))
      fail(Shown(value) + " does not match " + schema["pattern"].get<std::string>());
  }
  if (value.is_array()) {
    if (schema.contains("minItems") && value.size() < schema["minItems"].get<std::size_t>())
      fail("has " + std::to_string(value.size()) + " items, fewer than " + Shown(schema["minItems"]));
    if (schema.contains("maxItems") && value.size() > schema["maxItems"].get<std::size_t>())
      fail("has " + std::to_string(value.size()) + " items, more than " + Shown(schema["maxItems"]));
    if (schema.contains("items"))
      for (std::size_t i = 0; i < value.size(); ++i)
        Check(value[i], schema["items"], where + "/" + std::to_string(i), depth + 1, errors);
  }
  if (value.is_object()) {
    if (schema.contains("required"))
      for (const json& name : schema["required"])
        if (!value.contains(name.get<std::string>())) fail("lacks the required property '" + name.get<std::string>() + "'");
    const json properties = schema.value("properties", json::object());
    for (const auto& [key, item] : value.items()) {
      const std::string at = where + "/" + Escape(key);
      if (properties.contains(key)) {
        Check(item, properties[key], at, depth + 1, errors);
      } else if (schema.contains("additionalProperties")) {
        const json& extra = schema["additionalProperties"];
        if (extra.is_boolean() && !extra.get<bool>())
          fail("has the property '" + key + "', which the schema does not allow");
        else
          Check(item, extra, at, depth + 1, errors);
      }
    }
  }
  auto matches = [&](const json& sub) {
    std::vector<std::string> sub_errors;
    Check(value, sub, where, depth + 1, sub_errors);
    return sub_errors.empty();
  };
  if (schema.contains("allOf"))
    for (const json& sub : schema["allOf"]) Check(value, sub, where, depth + 1, errors);
  if (schema.contains("anyOf")) {
    bool any = false;
    for (const json& sub : schema["anyOf"]) any = any || matches(sub);
    if (!any) fail(Shown(value) + " matches none of anyOf");
  }
  if (schema.contains("oneOf")) {
    int count = 0;
    for (const json& sub : schema["oneOf"]) count += matches(sub);
    if (count != 1) fail(Shown(value) + " matches " + std::to_string(count) + " of oneOf, not exactly one");
  }
}

void JsonSchemaValidator::CheckSchema(const json& schema) const { CheckSchema(schema, "", 0); }

void JsonSchemaValidator::CheckSchema(const json& schema, const std::string& where, int depth) const {
  if (depth > 64) throw std::invalid_argument("schema nesting (or a $ref cycle) deeper than 64 at " + where);
  if (schema.is_boolean()) return;
  if (!schema.is_object()) throw std::invalid_argument("a schema must be an object or a boolean at " + where);
  for (const auto& [keyword, value] : schema.items()) {
    if (Annotations().count(keyword)) continue;
    if (!Keywords().count(keyword))
      throw std::invalid_argument("unsupported JSON Schema keyword '" + keyword + "' at " + where);
    if (keyword == "$ref") {
      CheckSchema(Resolve(value.get<std::string>()), where + "/$ref", depth + 1);
    } else if (keyword == "properties") {
      for (const auto& [name, sub] : value.items()) CheckSchema(sub, where + "/properties/" + name, depth + 1);
    } else if (keyword == "items" || (keyword == "additionalProperties" && value.is_object())) {
      CheckSchema(value, where + "/" + keyword, depth + 1);
    } else if (keyword == "oneOf" || keyword == "anyOf" || keyword == "allOf") {
      for (std::size_t i = 0; i < value.size(); ++i)
        CheckSchema(value[i], where + "/" + keyword + "/" + std::to_string(i), depth + 1);
    } else if (keyword == "type") {
      for (const json& t : value.is_array() ? value : json::array({value})) HasType(nullptr, t.get<std::string>());
    }
  }
}

std::string JoinErrors(const std::vector<std::string>& errors) {
  std::string out;
  for (const std::string& e : errors) out += e + "\n";
  return out;
}

}  // namespace anchoring::testing
