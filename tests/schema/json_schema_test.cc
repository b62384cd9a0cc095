// The validator that the API tests trust: each keyword accepts what it should
// and rejects what it should (so a schema check in another test can fail).
#include "anchoring/testing/json_schema.h"

#include <gtest/gtest.h>

#include <stdexcept>

namespace anchoring::testing {
namespace {

using nlohmann::json;

class JsonSchemaTest : public ::testing::Test {
 protected:
  // Valid when there are no errors; the errors are printed otherwise.
  bool Valid(const json& value, const json& schema) {
    const std::vector<std::string> errors = validator_.Validate(value, schema);
    if (!errors.empty()) last_ = JoinErrors(errors);
    return errors.empty();
  }
  JsonSchemaValidator validator_{json::parse(R"({
      "components": {"schemas": {
        "Position": {"type": "object", "required": ["x"], "additionalProperties": false,
                     "properties": {"x": {"type": "number"}}},
        "Loop": {"$ref": "#/components/schemas/Loop"}}}})")};
  std::string last_;
};

TEST_F(JsonSchemaTest, Types) {
  EXPECT_TRUE(Valid(1, {{"type", "integer"}}));
  EXPECT_TRUE(Valid(2.0, {{"type", "integer"}}));  // a whole number is an integer (JSON Schema 2020-12)
  EXPECT_FALSE(Valid(2.5, {{"type", "integer"}}));
  EXPECT_TRUE(Valid(2.5, {{"type", "number"}}));
  EXPECT_FALSE(Valid("2", {{"type", "number"}}));
  EXPECT_FALSE(Valid(true, {{"type", "number"}}));
  EXPECT_TRUE(Valid(nullptr, {{"type", {"string", "null"}}}));
  EXPECT_TRUE(Valid("a", {{"type", {"string", "null"}}}));
  EXPECT_FALSE(Valid(1, {{"type", {"string", "null"}}}));
  EXPECT_TRUE(Valid(nullptr, {{"type", "string"}, {"nullable", true}}));
  EXPECT_FALSE(Valid(nullptr, {{"type", "string"}}));
  EXPECT_FALSE(Valid(json::array(), {{"type", "object"}}));
  EXPECT_FALSE(Valid(json::object(), {{"type", "array"}}));
  EXPECT_TRUE(Valid(false, {{"type", "boolean"}}));
}

TEST_F(JsonSchemaTest, ObjectsRequiredAndAdditionalProperties) {
  const json schema = {{"type", "object"},
                       {"required", {"a"}},
                       {"additionalProperties", false},
                       {"properties", {{"a", {{"type", "string"}}}, {"b", {{"type", "integer"}}}}}};
  EXPECT_TRUE(Valid({{"a", "x"}, {"b", 1}}, schema)) << last_;
  EXPECT_FALSE(Valid({{"b", 1}}, schema));
  EXPECT_FALSE(Valid({{"a", "x"}, {"c", 1}}, schema));
  EXPECT_FALSE(Valid({{"a", 1}}, schema));
  EXPECT_EQ(validator_.Validate({{"a", "x"}, {"b", "y"}}, schema), std::vector<std::string>{"/b: is \"y\", not integer"});
  const json map = {{"type", "object"}, {"additionalProperties", {{"type", "number"}}}};
  EXPECT_TRUE(Valid({{"bowl", 0.5}}, map));
  EXPECT_FALSE(Valid({{"bowl", "high"}}, map));
}

TEST_F(JsonSchemaTest, ArraysEnumConstAndRanges) {
  const json list = {{"type", "array"}, {"items", {{"type", "string"}}}, {"minItems", 1}, {"maxItems", 2}};
  EXPECT_TRUE(Valid({"a", "b"}, list));
  EXPECT_FALSE(Valid(json::array(), list));
  EXPECT_FALSE(Valid({"a", "b", "c"}, list));
  EXPECT_EQ(validator_.Validate({"a", 3}, list), std::vector<std::string>{"/1: is 3, not string"});
  EXPECT_TRUE(Valid("lost", {{"enum", {"active", "lost"}}}));
  EXPECT_FALSE(Valid("gone", {{"enum", {"active", "lost"}}}));
  EXPECT_TRUE(Valid("Edge", {{"const", "Edge"}}));
  EXPECT_FALSE(Valid("Node", {{"const", "Edge"}}));
  EXPECT_TRUE(Valid(1, {{"minimum", 0}, {"maximum", 1}}));
  EXPECT_FALSE(Valid(1.01, {{"minimum", 0}, {"maximum", 1}}));
  EXPECT_FALSE(Valid(-0.01, {{"minimum", 0}, {"maximum", 1}}));
  EXPECT_TRUE(Valid("ab", {{"minLength", 2}, {"maxLength", 2}}));
  EXPECT_FALSE(Valid("abc", {{"maxLength", 2}}));
  EXPECT_TRUE(Valid("3289344d", {{"pattern", "^[0-9a-f]{8}$"}}));
  EXPECT_FALSE(Valid("3289344D", {{"pattern", "^[0-9a-f]{8}$"}}));
}

TEST_F(JsonSchemaTest, OneOfAnyOfAllOf) {
  const json one = {{"oneOf", {{{"type", "integer"}}, {{"type", "number"}}}}};
  EXPECT_TRUE(Valid(1.5, one));
  EXPECT_FALSE(Valid(1, one)) << "an integer is also a number: two of oneOf match";
  EXPECT_FALSE(Valid("x", one));
  const json any = {{"anyOf", {{{"type", "integer"}}, {{"type", "null"}}}}};
  EXPECT_TRUE(Valid(nullptr, any));
  EXPECT_FALSE(Valid("x", any));
  const json all = {{"allOf", {{{"minimum", 1}}, {{"maximum", 2}}}}};
  EXPECT_TRUE(Valid(1.5, all));
  EXPECT_FALSE(Valid(3, all));
}

TEST_F(JsonSchemaTest, RefsResolveWithinTheDocument) {
  const json schema = {{"$ref", "#/components/schemas/Position"}};
  EXPECT_TRUE(Valid({{"x", 1.0}}, schema));
  EXPECT_FALSE(Valid({{"x", 1.0}, {"y", 2.0}}, schema));
  EXPECT_EQ(validator_.ValidateAt({{"x", "one"}}, "/components/schemas/Position"),
            std::vector<std::string>{"/x: is \"one\", not number"});
  EXPECT_TRUE(Valid({{"x", 1.0}}, {{"type", "array"}, {"items", schema}}) == false);
  EXPECT_THROW(Valid(1, {{"$ref", "#/components/schemas/Nope"}}), std::invalid_argument);
  EXPECT_THROW(Valid(1, {{"$ref", "other.json#/x"}}), std::invalid_argument);
  EXPECT_THROW(Valid(1, {{"$ref", "#/components/schemas/Loop"}}), std::invalid_argument);
}

// A keyword the validator does not check is an error, not silently passed.
TEST_F(JsonSchemaTest, UnsupportedKeywordsThrow) {
  EXPECT_THROW(Valid(1, {{"multipleOf", 2}}), std::invalid_argument);
  EXPECT_THROW(Valid(1, {{"type", "float"}}), std::invalid_argument);
  EXPECT_NO_THROW(Valid(1, {{"description", "d"}, {"example", 1}, {"format", "int64"}}));
}

}  // namespace
}  // namespace anchoring::testing
