// schema/api/openapi.json on its own: every schema uses only keywords the
// validator checks, every response has an example and every example matches
// its schema, and the error schema is the one in schema/api/error.schema.json.
// (tests/server/api_openapi_test.cc checks the real responses against it.)
#include "anchoring/testing/json_schema.h"

#include <gtest/gtest.h>

#include <fstream>

namespace anchoring::testing {
namespace {

using nlohmann::json;

json ReadJson(const std::string& name) {
  std::ifstream in(std::string(ANCHORING_SCHEMA_DIR) + "/" + name);
  EXPECT_TRUE(in.good()) << name;
  return json::parse(in);
}

class OpenApiTest : public ::testing::Test {
 protected:
  json doc_ = ReadJson("openapi.json");
  JsonSchemaValidator validator_{doc_};
};

TEST_F(OpenApiTest, IsOpenApi31WithPathsAndSchemas) {
  EXPECT_EQ(doc_["openapi"], "3.1.0");
  EXPECT_FALSE(doc_["paths"].empty());
  for (const auto& [name, schema] : doc_["components"]["schemas"].items())
    EXPECT_NO_THROW(validator_.CheckSchema(schema)) << name;
}

// Every operation's request body and every response: a JSON schema and an
// example that matches it.
TEST_F(OpenApiTest, EveryResponseHasAnExampleThatMatchesItsSchema) {
  int checked = 0;
  for (const auto& [path, item] : doc_["paths"].items()) {
    for (const auto& [method, operation] : item.items()) {
      for (const json& parameter : operation.value("parameters", json::array()))
        EXPECT_NO_THROW(validator_.CheckSchema(parameter["schema"])) << path << " " << parameter["name"];
      if (operation.contains("requestBody")) {  // a write's body: a schema and a valid example
        const json& media = operation["requestBody"]["content"]["application/json"];
        ASSERT_TRUE(media.contains("schema") && media.contains("example")) << method << " " << path;
        EXPECT_EQ(JoinErrors(validator_.Validate(media["example"], media["schema"])), "") << method << " " << path;
        ++checked;
      }
      ASSERT_TRUE(operation.contains("responses")) << path;
      for (const auto& [status, response] : operation["responses"].items()) {
        const std::string where = method + " " + path + " " + status;
        ASSERT_TRUE(response.contains("content")) << where;
        // The one documented media type: JSON, or /metrics' Prometheus text.
        ASSERT_EQ(response["content"].size(), 1u) << where;
        const json& media = response["content"].begin().value();
        ASSERT_TRUE(media.contains("schema")) << where;
        ASSERT_TRUE(media.contains("example")) << where;
        EXPECT_EQ(JoinErrors(validator_.Validate(media["example"], media["schema"])), "") << where;
        if (status[0] != '2') {  // a failure (201 Created is a success)
          EXPECT_EQ(media["example"]["error"]["code"], std::stoi(status)) << where;
        }
        ++checked;
      }
    }
  }
  EXPECT_GE(checked, 30);
}

// The transport's errors (README.md, API, Security), one example per status.
TEST_F(OpenApiTest, TransportErrorExamplesMatchTheErrorSchema) {
  const json& errors = doc_["x-anchord-transport-errors"];
  for (const char* status : {"400", "401", "403", "404", "405", "413", "415", "429"}) {
    ASSERT_TRUE(errors.contains(status)) << status;
    EXPECT_EQ(JoinErrors(validator_.ValidateAt(errors[status], "/components/schemas/Error")), "") << status;
    EXPECT_EQ(errors[status]["error"]["code"], std::stoi(status));
  }
}

// The validator is not a rubber stamp: broken examples fail.
TEST_F(OpenApiTest, BrokenExamplesFail) {
  json error = doc_["x-anchord-transport-errors"]["404"];
  error["error"].erase("request_id");
  EXPECT_NE(validator_.ValidateAt(error, "/components/schemas/Error"), std::vector<std::string>{});
  json anchor = doc_["paths"]["/api/v1/anchors/{anchor_id}"]["get"]["responses"]["200"]["content"]["application/json"]["example"];
  anchor["state"] = "vanished";
  EXPECT_NE(validator_.ValidateAt(anchor, "/components/schemas/Anchor"), std::vector<std::string>{});
  anchor["state"] = "active";
  anchor["colour"] = "red";
  EXPECT_NE(validator_.ValidateAt(anchor, "/components/schemas/Anchor"), std::vector<std::string>{});
}

// schema/api/error.schema.json (for clients that want only it) is the document's Error.
TEST_F(OpenApiTest, ErrorSchemaFileIsTheDocumentsError) {
  json file = ReadJson("error.schema.json");
  for (const char* annotation : {"$schema", "$id", "title"}) file.erase(annotation);
  EXPECT_EQ(file, doc_["components"]["schemas"]["Error"]);
}

}  // namespace
}  // namespace anchoring::testing
