// schema/api/openapi.json against the real server: GET /api/v1/openapi.json
// serves the embedded document; every route in the router is documented and
// every documented path is routed; and for every documented route and status,
// a real request gets that status with a body that matches the documented
// schema (and the documented headers). A route or status added later without
// documentation, or documented without a case here, fails.
#include "anchoring/server/server.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <set>

#include "anchoring/affordance/knowledge_base.h"
#include "anchoring/testing/fake_conceptnet.h"
#include "anchoring/testing/json_schema.h"
#include "served_engine.h"

namespace anchoring::server {
namespace {

using nlohmann::json;

json ReadDocument() {
  std::ifstream in(std::string(ANCHORING_SCHEMA_DIR) + "/openapi.json");
  return json::parse(in);
}

// Which server answers a case: the full one (a source of detections, so no
// camera image), one whose ConceptNet base is empty (503), one whose rate
// limit is spent (429), or one on a camera (PaintedFrames).
enum class Served { kFull, kEmptyBase, kSpent, kCamera };

// One documented (method, path, status) and a real request that gets it.
// Write cases send `body` as application/json (these servers have no token).
struct Case {
  Case(std::string path, std::string status, std::string target, Served served = Served::kFull,
       std::string method = "GET", std::string body = "")
      : path(std::move(path)), status(std::move(status)), target(std::move(target)), served(served),
        method(std::move(method)), body(std::move(body)) {}
  std::string path;    // the documented path
  std::string status;  // the documented status
  std::string target;  // a real request that gets it
  Served served;
  std::string method;
  std::string body;
};

std::string Lower(std::string text) {
  for (char& c : text) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return text;
}

const std::vector<Case>& Cases() {
  static const std::vector<Case> kCases = {
      {"/api/v1/health", "200", "/api/v1/health"},
      {"/api/v1/health", "400", "/api/v1/health?verbose=1"},
      {"/api/v1/anchors", "200", "/api/v1/anchors"},
      {"/api/v1/anchors", "400", "/api/v1/anchors?state=gone"},
      {"/api/v1/anchors/{anchor_id}", "200", "/api/v1/anchors/bowl-1"},
      {"/api/v1/anchors/{anchor_id}", "400", "/api/v1/anchors/NOT%20AN%20ID"},
      {"/api/v1/anchors/{anchor_id}", "404", "/api/v1/anchors/nope-9"},
      {"/api/v1/anchors/{anchor_id}/history", "200", "/api/v1/anchors/whisk-1/history?limit=3"},
      {"/api/v1/anchors/{anchor_id}/history", "400", "/api/v1/anchors/whisk-1/history?limit=0"},
      {"/api/v1/anchors/{anchor_id}/history", "404", "/api/v1/anchors/nope-9/history"},
      {"/api/v1/events", "200", "/api/v1/events"},
      {"/api/v1/events", "400", "/api/v1/events?kind=eat"},
      {"/api/v1/actions", "200", "/api/v1/actions"},
      {"/api/v1/actions", "400", "/api/v1/actions?anchor_id=NOT!"},
      {"/api/v1/affordances", "200", "/api/v1/affordances?concept=wooden_spoon&action=stir"},
      {"/api/v1/affordances", "400", "/api/v1/affordances?concept=spoon"},
      {"/api/v1/affordances", "503", "/api/v1/affordances?concept=spoon&action=stir", Served::kEmptyBase},
      {"/api/v1/conceptnet/query", "200", "/api/v1/conceptnet/query?node=/c/en/spoon&limit=3"},
      {"/api/v1/conceptnet/query", "400", "/api/v1/conceptnet/query?rel="},
      {"/api/v1/conceptnet/query", "503", "/api/v1/conceptnet/query?node=/c/en/spoon", Served::kEmptyBase},
      {"/api/v1/conceptnet/relatedness", "200", "/api/v1/conceptnet/relatedness?node1=spoon&node2=fork"},
      {"/api/v1/conceptnet/relatedness", "400", "/api/v1/conceptnet/relatedness?node1=spoon"},
      {"/api/v1/conceptnet/relatedness", "503", "/api/v1/conceptnet/relatedness?node1=spoon&node2=fork",
       Served::kEmptyBase},
      {"/api/v1/conceptnet/uri", "200", "/api/v1/conceptnet/uri?language=en&text=Wooden%20Spoon"},
      {"/api/v1/conceptnet/uri", "400", "/api/v1/conceptnet/uri?language=en"},
      {"/api/v1/conceptnet/c/{language}/{term}", "200", "/api/v1/conceptnet/c/en/knife?limit=2"},
      {"/api/v1/conceptnet/c/{language}/{term}", "400", "/api/v1/conceptnet/c/en/knife?limit=0"},
      {"/api/v1/conceptnet/c/{language}/{term}", "503", "/api/v1/conceptnet/c/en/knife", Served::kEmptyBase},
      {"/api/v1/openapi.json", "200", "/api/v1/openapi.json"},
      {"/api/v1/openapi.json", "400", "/api/v1/openapi.json?format=yaml"},
      {"/api/v1/query", "200", "/api/v1/query?action=stir"},
      {"/api/v1/query", "400", "/api/v1/query"},
      {"/api/v1/query", "422", "/api/v1/query?action=juggle"},
      {"/api/v1/ask", "200", "/api/v1/ask", Served::kFull, "POST", R"({"question": "where is the bowl?"})"},
      {"/api/v1/ask", "400", "/api/v1/ask", Served::kFull, "POST", R"({"question": "x", "tone": 1})"},
      {"/api/v1/ask", "422", "/api/v1/ask", Served::kFull, "POST", R"({"question": "which anchor is being frobnicated?"})"},
      // Before the episode cases: this one stores episode 1.
      {"/api/v1/sentences", "201", "/api/v1/sentences", Served::kFull, "POST",
       R"({"text": "put the whisk into the bowl", "from": 0, "to": 4000000000})"},
      {"/api/v1/sentences", "400", "/api/v1/sentences", Served::kFull, "POST", R"({"text": "x", "from": 1})"},
      {"/api/v1/sentences", "422", "/api/v1/sentences", Served::kFull, "POST",
       R"({"text": "stir the zorblax", "from": 0, "to": 1})"},
      {"/api/v1/episodes", "200", "/api/v1/episodes"},
      {"/api/v1/episodes", "400", "/api/v1/episodes?limit=0"},
      {"/api/v1/episodes", "422", "/api/v1/episodes?action=juggle"},
      {"/api/v1/episodes/{episode_id}", "200", "/api/v1/episodes/1"},
      {"/api/v1/episodes/{episode_id}", "400", "/api/v1/episodes/abc"},
      {"/api/v1/episodes/{episode_id}", "404", "/api/v1/episodes/99"},
      // After the sentence above, the full engine has one labelled episode to
      // train on; the second request comes while the first job runs.
      {"/api/v1/models/train", "400", "/api/v1/models/train", Served::kFull, "POST", R"({"kind": "svm"})"},
      {"/api/v1/models/train", "202", "/api/v1/models/train", Served::kFull, "POST", R"({"builtin_data": false})"},
      {"/api/v1/models/train", "409", "/api/v1/models/train", Served::kFull, "POST", R"({"builtin_data": false})"},
      {"/api/v1/models", "200", "/api/v1/models"},
      {"/api/v1/models", "400", "/api/v1/models?x=1"},
      {"/api/v1/jobs", "200", "/api/v1/jobs"},
      {"/api/v1/jobs", "400", "/api/v1/jobs?x=1"},
      {"/api/v1/jobs/{job_id}", "200", "/api/v1/jobs/1"},
      {"/api/v1/jobs/{job_id}", "400", "/api/v1/jobs/abc"},
      {"/api/v1/jobs/{job_id}", "404", "/api/v1/jobs/99"},
      {"/api/v1/camera.jpg", "200", "/api/v1/camera.jpg", Served::kCamera},
      {"/api/v1/camera.jpg", "400", "/api/v1/camera.jpg?quality=5", Served::kCamera},
      {"/api/v1/camera.jpg", "503", "/api/v1/camera.jpg"},
      {"/metrics", "200", "/metrics"},
      {"/metrics", "400", "/metrics?format=json"},
      {"/api/v1/stream", "400", "/api/v1/stream"},
  };
  return kCases;
}

class OpenApiConformanceTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = std::filesystem::temp_directory_path() / ("anchord_api_openapi_" + std::to_string(::getpid()));
    std::filesystem::create_directories(dir_);
    testing::WriteSmallConceptNetCsv(dir_ / "kitchen.csv");
    auto kb = affordance::KnowledgeBase::Open(full_.db());
    ASSERT_TRUE(kb.ok()) << kb.status();
    ASSERT_TRUE((*kb)->Import(dir_ / "kitchen.csv").ok());
    kb->reset();

    pipeline::EngineOptions options;
    options.playback = {*sensor::Rate::Parse("max"), false};
    options.db_path = options.conceptnet_db = full_.db();
    options.conceptnet_offline = true;
    options.models_dir = (dir_ / "models").string();
    ASSERT_TRUE(full_.Start(std::make_unique<ScriptedDetections>(), options, clock_).ok());

    pipeline::EngineOptions empty = options;
    empty.db_path = empty.conceptnet_db = empty_base_.db();
    empty.models_dir.clear();
    ASSERT_TRUE(empty_base_.Start(std::make_unique<ScriptedDetections>(), empty, clock_).ok());
    pipeline::EngineOptions camera;
    camera.playback = options.playback;
    ASSERT_TRUE(camera_.Start(std::make_unique<PaintedFrames>(), camera, clock_).ok());

    // A second server on the full engine whose one token per client is gone
    // after the first request (and refills in about 11 days).
    ServerOptions spent;
    spent.port = 0;
    spent.rate_limit = 1e-6;
    spent.rate_burst = 1;
    spent.rate_limit_loopback = true;
    spent_ = std::make_unique<Server>(spent, full_.engine());
    ASSERT_TRUE(spent_->Start().ok());
    ASSERT_EQ(client::Client("127.0.0.1", spent_->port()).Get("/api/v1/health")->status, 200);
  }
  void TearDown() override {
    if (spent_) spent_->Stop();
    std::filesystem::remove_all(dir_);
  }

  Result<client::Response> Request(Served served, const std::string& target, const std::string& method = "GET",
                                   const std::string& body = "") {
    const std::uint16_t port = served == Served::kFull        ? full_.port()
                               : served == Served::kEmptyBase ? empty_base_.port()
                               : served == Served::kCamera    ? camera_.port()
                                                              : spent_->port();
    client::Client client("127.0.0.1", port);
    if (method == "GET") return client.Get(target);
    return client.Request(method, target, body, {{"Content-Type", "application/json"}});
  }

  std::filesystem::path dir_;
  SystemClock clock_;  // health's uptime_s is against the system clock
  ServedEngine full_{"api_openapi_full"};
  ServedEngine empty_base_{"api_openapi_empty"};
  ServedEngine camera_{"api_openapi_camera"};
  std::unique_ptr<Server> spent_;
  json doc_ = ReadDocument();
  testing::JsonSchemaValidator validator_{doc_};
};

// The served document is the file, byte for byte as JSON.
TEST_F(OpenApiConformanceTest, ServesTheDocument) {
  Result<client::Response> r = Request(Served::kFull, "/api/v1/openapi.json");
  ASSERT_TRUE(r.ok()) << r.status();
  EXPECT_EQ(r->status, 200);
  EXPECT_EQ(r->headers.at("content-type"), "application/json");
  EXPECT_EQ(r->json(), doc_);
}

// Every route is documented and every documented path is routed.
TEST_F(OpenApiConformanceTest, RoutesAndDocumentAgree) {
  std::set<std::pair<std::string, std::string>> routed, documented;
  for (const auto& [method, pattern] : full_.server().routes()) routed.emplace(method, pattern);
  for (const auto& [path, item] : doc_["paths"].items())
    for (const auto& [method, operation] : item.items()) {
      std::string upper = method;
      for (char& ch : upper) ch = static_cast<char>(std::toupper(static_cast<unsigned char>(ch)));
      documented.emplace(upper, path);
    }
  for (const auto& route : routed)
    EXPECT_TRUE(documented.count(route)) << route.first << " " << route.second << " is routed but not documented";
  for (const auto& route : documented)
    EXPECT_TRUE(routed.count(route)) << route.first << " " << route.second << " is documented but not routed";
  EXPECT_FALSE(routed.empty());
}

// Every documented (method, path, status) has a case, and every case is documented.
TEST_F(OpenApiConformanceTest, EveryDocumentedStatusHasACase) {
  std::set<std::string> documented, cased;
  for (const auto& [path, item] : doc_["paths"].items())
    for (const auto& [method, operation] : item.items())
      for (const auto& [status, response] : operation.at("responses").items())
        documented.insert(method + " " + path + " " + status);
  for (const Case& c : Cases()) cased.insert(Lower(c.method) + " " + c.path + " " + c.status);
  for (const auto& [path, item] : doc_["paths"].items())
    if (item.contains("get")) cased.insert("get " + path + " 429");  // every GET route, below
  for (const auto& d : documented) EXPECT_TRUE(cased.count(d)) << d << " has no case";
  for (const auto& c : cased) EXPECT_TRUE(documented.count(c)) << c << " is not documented";
}

// The real responses match the document: status, schema and headers.
TEST_F(OpenApiConformanceTest, RealResponsesMatchTheDocumentedSchemas) {
  std::vector<Case> cases = Cases();
  for (const auto& [path, item] : doc_["paths"].items()) {
    if (!item.contains("get")) continue;
    std::string target = path;  // fill the captures with values that route
    const std::vector<std::pair<std::string, std::string>> captures = {
        {"{anchor_id}", "bowl-1"}, {"{language}", "en"}, {"{term}", "knife"}, {"{episode_id}", "1"}, {"{job_id}", "1"}};
    for (const auto& [name, value] : captures)
      if (const auto at = target.find(name); at != std::string::npos) target.replace(at, name.size(), value);
    cases.push_back({path, "429", target, Served::kSpent});
  }
  for (const Case& c : cases) {
    SCOPED_TRACE(c.method + " " + c.target + " (" + c.status + ")");
    const json& response = doc_["paths"][c.path][Lower(c.method)]["responses"][c.status];
    ASSERT_TRUE(response.is_object()) << "not documented";
    Result<client::Response> r = Request(c.served, c.target, c.method, c.body);
    ASSERT_TRUE(r.ok()) << r.status();
    EXPECT_EQ(std::to_string(r->status), c.status) << r->body;
    // The documented media type; /metrics' 200 is Prometheus text, camera.jpg's a JPEG, the rest JSON.
    const std::string media = response["content"].begin().key();
    EXPECT_EQ(r->headers.at("content-type"), media);
    if (media != "application/json") {
      EXPECT_FALSE(r->body.empty());
      continue;
    }
    const json body = r->json();
    ASSERT_FALSE(body.is_discarded()) << r->body;
    EXPECT_EQ(testing::JoinErrors(validator_.Validate(body, response["content"]["application/json"]["schema"])), "")
        << body.dump();
    const json headers = response.value("headers", json::object());  // kept: items() refers into it
    for (const auto& [header, spec] : headers.items()) {
      const std::string lower = Lower(header);
      ASSERT_TRUE(r->headers.count(lower)) << header;
      const std::string& value = r->headers.at(lower);
      const json typed = spec["schema"].value("type", "") == "integer" ? json(std::stol(value)) : json(value);
      EXPECT_EQ(testing::JoinErrors(validator_.Validate(typed, spec["schema"])), "") << header << ": " << value;
    }
  }
}

}  // namespace
}  // namespace anchoring::server
