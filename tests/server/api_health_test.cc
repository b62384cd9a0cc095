// The API through its published interface: an in-process Server on an
// ephemeral loopback port, spoken to with the clients/cpp library. Bodies are
// compared exactly (the random request_id is checked for shape, then dropped).
#include "anchoring/server/server.h"

#include <gtest/gtest.h>

#include <regex>
#include <thread>

#include "anchoring/client/client.h"

namespace anchoring::server {
namespace {

using nlohmann::json;

// A recording of `n` frames of 640x480.
class FakeRecording final : public sensor::FrameSource {
 public:
  explicit FakeRecording(int n) : n_(n) {}
  Status Open() override { return OkStatus(); }
  Result<Frame> Next() override {
    if (next_ >= n_) return OutOfRangeError("end");
    Frame f = Frame::Organized(640, 480, Intrinsics{});
    f.stamp = TimeFromSeconds(100 + next_ / 30.0);
    f.sequence = next_++;
    return f;
  }
  std::string description() const override { return "fake:3"; }

 private:
  int n_, next_ = 0;
};

class ApiTest : public ::testing::Test {
 protected:
  void SetUp() override {
    sensor::PlaybackOptions playback{*sensor::Rate::Parse("max"), false};
    pipeline::EngineOptions engine_options;
    engine_options.playback = playback;
    engine_options.log_stats = false;
    auto engine = pipeline::Engine::Open(std::make_unique<FakeRecording>(3), engine_options, clock_);
    ASSERT_TRUE(engine.ok()) << engine.status();
    engine_ = std::move(engine).value();
    ServerOptions options;
    options.port = 0;
    options.version = "9.9.9";
    server_ = std::make_unique<Server>(options, *engine_);
    ASSERT_TRUE(server_->Start().ok());
    engine_->Start();
    ASSERT_TRUE(engine_->WaitForSourceEnd(std::chrono::seconds(5)));
    client_ = std::make_unique<client::Client>("127.0.0.1", server_->port());
  }
  void TearDown() override {
    if (server_) server_->Stop();
    if (engine_) engine_->Stop();
  }

  // The body of an error response, with its request_id checked and removed.
  static json ErrorWithoutId(const client::Response& r) {
    json body = r.json();
    EXPECT_TRUE(std::regex_match(body["error"]["request_id"].get<std::string>(), std::regex("[0-9a-f]{8}")));
    body["error"].erase("request_id");
    return body;
  }

  SystemClock clock_;
  std::unique_ptr<pipeline::Engine> engine_;
  std::unique_ptr<Server> server_;
  std::unique_ptr<client::Client> client_;
};

// /health reports the source, the frames received and their size.
TEST_F(ApiTest, HealthReportsFramesReceived) {
  Result<client::Response> r = client_->Get("/api/v1/health");
  ASSERT_TRUE(r.ok()) << r.status();
  EXPECT_EQ(r->status, 200);
  EXPECT_EQ(r->headers.at("content-type"), "application/json");
  json body = r->json();
  EXPECT_GE(body["uptime_s"].get<double>(), 0.0);
  EXPECT_GT(body["last_frame_stamp"].get<double>(), 0.0);
  body.erase("uptime_s");
  body.erase("last_frame_stamp");
  for (const char* timing : {"frame_rate", "perception_ms", "anchoring_ms"}) {
    EXPECT_GE(body[timing].get<double>(), 0.0) << timing;
    body.erase(timing);  // depends on the machine's speed
  }
  EXPECT_EQ(body, json({{"status", "ok"},
                        {"version", "9.9.9"},
                        {"source", "fake:3"},
                        {"source_state", "ended"},
                        {"frames_received", 3},
                        {"frame_width", 640},
                        {"frame_height", 480},
                        {"percepts", 0},
                        {"anchors", 0},
                        {"history", false},
                        {"action_model", "none"},
                        {"live_actions", 0}}));
}

TEST_F(ApiTest, UnknownRouteIs404InTheErrorShape) {
  Result<client::Response> r = client_->Get("/api/v1/nothing");
  ASSERT_TRUE(r.ok());
  EXPECT_EQ(r->status, 404);
  EXPECT_EQ(ErrorWithoutId(*r), json::parse(R"({"error": {"code": 404, "status": "NOT_FOUND",
      "message": "no route for /api/v1/nothing", "details": {"path": "/api/v1/nothing"}}})"));
}

TEST_F(ApiTest, WrongMethodIs405WithAllow) {
  Result<client::Response> r = client_->Request("DELETE", "/api/v1/health");
  ASSERT_TRUE(r.ok());
  EXPECT_EQ(r->status, 405);
  EXPECT_EQ(r->headers.at("allow"), "GET");
  EXPECT_EQ(ErrorWithoutId(*r), json::parse(R"({"error": {"code": 405, "status": "METHOD_NOT_ALLOWED",
      "message": "method DELETE is not allowed on /api/v1/health; allowed: GET",
      "details": {"method": "DELETE", "allow": "GET"}}})"));
}

TEST_F(ApiTest, UnknownQueryParameterIs400NamingIt) {
  Result<client::Response> r = client_->Get("/api/v1/health?verbose=1");
  ASSERT_TRUE(r.ok());
  EXPECT_EQ(r->status, 400);
  EXPECT_EQ(ErrorWithoutId(*r), json::parse(R"({"error": {"code": 400, "status": "INVALID_ARGUMENT",
      "message": "unknown query parameter 'verbose'", "details": {"field": "verbose"}}})"));
}

// No path escapes: '..' (even percent-encoded) is refused before routing.
TEST_F(ApiTest, DotDotPathIs400) {
  for (const char* target : {"/../../etc/passwd", "/api/v1/%2e%2e/%2e%2e/etc/passwd"}) {
    Result<client::Response> r = client_->Get(target);
    ASSERT_TRUE(r.ok());
    EXPECT_EQ(r->status, 400) << target;
    EXPECT_EQ(ErrorWithoutId(*r), json::parse(R"({"error": {"code": 400, "status": "INVALID_ARGUMENT",
        "message": "'..' is not allowed in a path", "details": {"field": "path"}}})"));
  }
}

TEST_F(ApiTest, BadPercentEncodingIs400) {
  Result<client::Response> r = client_->Get("/api/v1/health%zz");
  ASSERT_TRUE(r.ok());
  EXPECT_EQ(r->status, 400);
  EXPECT_EQ(r->json()["error"]["message"], "bad percent-encoding in the request target");
}

// A body over the limit gets 413 RESOURCE_EXHAUSTED, and the server goes on serving.
TEST_F(ApiTest, OversizedBodyIs413AndServerKeepsServing) {
  Result<client::Response> r = client_->Request("POST", "/api/v1/health", std::string(2 << 20, 'x'));
  ASSERT_TRUE(r.ok()) << r.status();
  EXPECT_EQ(r->status, 413);
  EXPECT_EQ(r->json()["error"]["status"], "RESOURCE_EXHAUSTED");
  EXPECT_EQ(client_->Get("/api/v1/health")->status, 200);
}

// Garbage instead of HTTP gets a 400 and a closed connection, never a crash.
TEST_F(ApiTest, MalformedHttpIs400) {
  Result<client::Response> r = client_->Request("G E T", "/api/v1/health");
  ASSERT_TRUE(r.ok()) << r.status();
  EXPECT_EQ(r->status, 400);
  EXPECT_EQ(client_->Get("/api/v1/health")->status, 200);
}

// Binding an address that is not this machine's fails with a clear message.
TEST(ServerStartTest, UnbindableAddressIsUnavailable) {
  SystemClock clock;
  const pipeline::EngineOptions defaults;
  auto engine = pipeline::Engine::Open(std::make_unique<FakeRecording>(1), defaults, clock);
  ASSERT_TRUE(engine.ok());
  ServerOptions options;
  options.bind_address = "not-an-ip";
  Server bad(options, **engine);
  EXPECT_EQ(bad.Start().code(), StatusCode::kInvalidArgument);
}

}  // namespace
}  // namespace anchoring::server
