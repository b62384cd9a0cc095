// GET /anchors, /anchors/{id}, /anchors/{id}/history and /events through the
// real server, over a real SQLite file, on a scripted detections recording.
// Bodies are compared exactly; a FakeClock makes every time deterministic.
#include "anchoring/server/server.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>

#include "served_engine.h"

namespace anchoring::server {
namespace {

using nlohmann::json;

constexpr double kStart = 1'800'000'000.0;  // the FakeClock's start: frame 0's stamp after rebasing

class AnchorsApiTest : public ::testing::Test {
 protected:
  void SetUp() override {
    pipeline::EngineOptions options;
    options.playback = {*sensor::Rate::Parse("max"), false};
    options.db_path = served_.db();
    ASSERT_TRUE(served_.Start(std::make_unique<ScriptedDetections>(), options, clock_).ok());
  }

  json Get(const std::string& target, int want_status = 200) {
    json body = served_.Get(target, want_status).json();
    if (body.contains("error")) body["error"].erase("request_id");
    return body;
  }

  json Error(int code, const char* status, const std::string& message, json details) {
    return {{"error", {{"code", code}, {"status", status}, {"message", message}, {"details", details}}}};
  }

  FakeClock clock_{TimeFromSeconds(kStart)};
  ServedEngine served_{"api_anchors"};
};

json Bowl() {
  return {{"anchor_id", "bowl-1"},
          {"category", "bowl"},
          {"confidence", 1.0},
          {"category_distribution", {{"bowl", 1.0}}},
          {"state", "active"},
          {"confirmed", true},
          {"observations", 30},
          {"created", kStart},
          {"last_seen", kStart + 2.9},
          {"deleted_at", nullptr},
          {"position", {{"t", kStart + 2.9}, {"x", 0.0}, {"y", 0.0}, {"z", 1.0}}}};
}

// The live anchor space: one anchor per detected object, with the schema's field names.
TEST_F(AnchorsApiTest, ListsTheLiveAnchors) {
  json body = Get("/api/v1/anchors");
  ASSERT_EQ(body["anchors"].size(), 2u);
  EXPECT_EQ(body["at"], nullptr);
  EXPECT_EQ(body["anchors"][0], Bowl());
  EXPECT_EQ(body["anchors"][1]["anchor_id"], "whisk-1");
  EXPECT_NEAR(body["anchors"][1]["position"]["x"].get<double>(), 0.59, 1e-6);
  EXPECT_EQ(Get("/api/v1/anchors?category=whisk")["anchors"].size(), 1u);
  EXPECT_EQ(Get("/api/v1/anchors?state=lost")["anchors"].size(), 0u);
}

TEST_F(AnchorsApiTest, GetsOneAnchor) { EXPECT_EQ(Get("/api/v1/anchors/bowl-1"), Bowl()); }

// ?at= answers from the history: at frame 10 the whisk was at x = 0.40.
TEST_F(AnchorsApiTest, AnswersThePast) {
  json body = Get("/api/v1/anchors?at=" + std::to_string(kStart + 1.0));
  ASSERT_EQ(body["anchors"].size(), 2u);
  EXPECT_NEAR(body["anchors"][1]["position"]["x"].get<double>(), 0.40, 1e-6);
  EXPECT_EQ(Get("/api/v1/anchors?at=" + std::to_string(kStart - 10))["anchors"].size(), 0u);
  EXPECT_EQ(Get("/api/v1/anchors?at=2027-01-15T08:00:00Z")["anchors"].size(), 2u);
}

TEST_F(AnchorsApiTest, ReturnsAHistoryWindow) {
  json body = Get("/api/v1/anchors/whisk-1/history?from=" + std::to_string(kStart + 1.0) + "&limit=3");
  EXPECT_EQ(body["anchor_id"], "whisk-1");
  ASSERT_EQ(body["samples"].size(), 3u);
  EXPECT_NEAR(body["samples"][0]["t"].get<double>(), kStart + 1.0, 1e-6);
  EXPECT_NEAR(body["samples"][0]["x"].get<double>(), 0.40, 1e-6);
  EXPECT_NEAR(body["samples"][2]["x"].get<double>(), 0.42, 1e-6);
  EXPECT_EQ(Get("/api/v1/anchors/whisk-1/history")["samples"].size(), 30u);
}

TEST_F(AnchorsApiTest, ListsEvents) {
  json body = Get("/api/v1/events");
  ASSERT_EQ(body["events"].size(), 2u);
  body["events"][0].erase("event_id");
  EXPECT_EQ(body["events"][0],
            json({{"t", kStart}, {"kind", "acquire"}, {"anchor_id", "bowl-1"}, {"details", json::object()}}));
  EXPECT_EQ(Get("/api/v1/events?kind=acquire&anchor_id=whisk-1")["events"].size(), 1u);
  EXPECT_EQ(Get("/api/v1/events?kind=delete")["events"].size(), 0u);
}

// Bad input answers 4xx in the one error shape, naming the field.
TEST_F(AnchorsApiTest, BadInputIsAClearError) {
  EXPECT_EQ(Get("/api/v1/anchors/nope-9", 404),
            Error(404, "NOT_FOUND", "anchor 'nope-9' does not exist", {{"anchor_id", "nope-9"}}));
  EXPECT_EQ(Get("/api/v1/anchors/NOT%20AN%20ID", 400),
            Error(400, "INVALID_ARGUMENT", "'NOT AN ID' is not an anchor id (such as coffee-mug-1)",
                  {{"field", "anchor_id"}}));
  EXPECT_EQ(Get("/api/v1/anchors?at=yesterday", 400),
            Error(400, "INVALID_ARGUMENT",
                  "at: 'yesterday' is not a time: give seconds since the epoch or ISO 8601 UTC (2026-12-14T01:25:31Z)",
                  {{"field", "at"}}));
  EXPECT_EQ(Get("/api/v1/anchors/bowl-1/history?from=20&to=10", 400),
            Error(400, "INVALID_ARGUMENT",
                  "from (1970-01-01T00:00:20.000000Z) is after to (1970-01-01T00:00:10.000000Z)", {{"field", "from"}}));
  for (const char* limit : {"0", "100001", "-1", "ten", "99999999999999999999"})
    EXPECT_EQ(Get(std::string("/api/v1/anchors/bowl-1/history?limit=") + limit, 400)["error"]["details"],
              json({{"field", "limit"}}))
        << limit;
  EXPECT_EQ(Get("/api/v1/anchors?state=gone", 400)["error"]["details"], json({{"field", "state"}}));
  EXPECT_EQ(Get("/api/v1/events?kind=eat", 400)["error"]["details"], json({{"field", "kind"}}));
  EXPECT_EQ(Get("/api/v1/anchors/nope-9/history", 404)["error"]["status"], "NOT_FOUND");
  EXPECT_EQ(Get("/api/v1/health")["status"], "ok");  // and the daemon goes on serving
}

}  // namespace
}  // namespace anchoring::server
