// The WebSocket stream /api/v1/stream (issue 8) on a real socket: a Beast
// WebSocket client against a real Engine behind a real Server on loopback.
// The source hands out frames only when the test releases them, so every
// message is known in advance; no test waits on a clock.
#include "anchoring/server/server.h"

#include <gtest/gtest.h>
#include <sys/socket.h>
#include <sys/time.h>

#include <boost/asio/connect.hpp>
#include <boost/asio/ip/tcp.hpp>
#include <boost/beast/core.hpp>
#include <boost/beast/websocket.hpp>
#include <atomic>
#include <condition_variable>
#include <mutex>
#include <nlohmann/json.hpp>
#include <regex>
#include <sstream>
#include <thread>

#include "anchoring/client/client.h"
#include "stream_client.h"

namespace anchoring::server {
namespace {

namespace beast = boost::beast;
namespace net = boost::asio;
namespace websocket = beast::websocket;
using nlohmann::json;

// Frames on demand: `statics` bowls standing still, and, when `transients`
// is set, a new object of a new category in every frame (each acquired
// once, then deleted unconfirmed: events no newer message replaces).
// 10 Hz stamps.
class GatedSource final : public sensor::FrameSource {
 public:
  GatedSource(int statics, bool transients) : statics_(statics), transients_(transients) {}
  Status Open() override { return OkStatus(); }
  Result<Frame> Next() override {
    std::unique_lock lock(mutex_);
    changed_.wait(lock, [&] { return next_ < released_ || finished_; });
    if (next_ >= released_) return OutOfRangeError("end");
    Frame f;
    f.sequence = next_;
    f.stamp = TimeFromSeconds(next_ * 0.1);
    auto box = [](Eigen::Vector3f c, float half) { return AlignedBox3{c.array() - half, c.array() + half}; };
    for (int i = 0; i < statics_; ++i)
      f.detections.push_back({"bowl", 1.0f, box({0.3f * i, 0, 1}, 0.05f), "bowl_" + std::to_string(i)});
    if (transients_)
      f.detections.push_back({"thing" + std::to_string(next_), 1.0f, box({0.5f * next_, 3, 2}, 0.05f), "thing"});
    ++next_;
    return f;
  }
  std::string description() const override { return "gated"; }

  void Release(int frames) {
    std::lock_guard lock(mutex_);
    released_ += frames;
    changed_.notify_all();
  }
  void Finish() {
    std::lock_guard lock(mutex_);
    finished_ = true;
    changed_.notify_all();
  }

 private:
  const int statics_;
  const bool transients_;
  std::mutex mutex_;
  std::condition_variable changed_;
  int next_ = 0, released_ = 0;
  bool finished_ = false;
};

json BadMessage(const std::string& message, const std::string& field) {
  return {{"type", "error"},
          {"error",
           {{"code", 400}, {"status", "INVALID_ARGUMENT"}, {"message", message}, {"details", {{"field", field}}}}}};
}

class StreamTest : public ::testing::Test {
 protected:
  void Start(int statics, bool transients, ServerOptions server_options = {}) {
    auto source = std::make_unique<GatedSource>(statics, transients);
    source_ = source.get();
    pipeline::EngineOptions options;
    options.log_stats = false;
    options.playback = {*sensor::Rate::Parse("max"), false};
    Result<std::unique_ptr<pipeline::Engine>> engine = pipeline::Engine::Open(std::move(source), options, clock_);
    ASSERT_TRUE(engine.ok()) << engine.status();
    engine_ = std::move(engine).value();
    server_options.port = 0;
    server_ = std::make_unique<Server>(server_options, *engine_);
    ASSERT_TRUE(server_->Start().ok());
    // After the server's hub: when this listener has seen a frame, the hub has it too.
    listener_ = engine_->Subscribe([this](const pipeline::EngineEvent& e) {
      std::size_t n = 0;
      for (const anchors::AnchorEvent& a : e.events) n += a.kind != anchors::EventKind::kAction;
      anchor_events_ += n;
      published_ = e.frame;
    });
    engine_->Start();
  }
  void TearDown() override {
    if (source_) source_->Finish();
    if (engine_) engine_->Unsubscribe(listener_);
    if (server_) server_->Stop();
    if (engine_) engine_->Stop();
  }
  // Releases frames and waits until the pipeline has published them.
  void Play(int frames) {
    target_ += frames;
    source_->Release(frames);
    for (int i = 0; i < 10000 && published_.load() < static_cast<std::uint64_t>(target_); ++i)
      std::this_thread::sleep_for(std::chrono::milliseconds(1));
    ASSERT_EQ(published_.load(), static_cast<std::uint64_t>(target_));
  }
  std::string Metrics() {
    client::Client http("127.0.0.1", server_->port());
    Result<client::Response> r = http.Get("/metrics");
    EXPECT_TRUE(r.ok());
    return r.ok() ? r->body : "";
  }
  double Metric(const std::string& page, const std::string& name) {
    std::istringstream in(page);
    for (std::string line; std::getline(in, line);)
      if (line.rfind(name + " ", 0) == 0) return std::stod(line.substr(name.size() + 1));
    ADD_FAILURE() << name << " is not on the page";
    return -1;
  }

  FakeClock clock_{TimeFromSeconds(1'800'000'000.0)};
  GatedSource* source_ = nullptr;
  std::unique_ptr<pipeline::Engine> engine_;
  std::unique_ptr<Server> server_;
  int target_ = 0;
  std::uint64_t listener_ = 0;
  std::atomic<std::size_t> anchor_events_{0};  // anchor.* events the engine published
  std::atomic<std::uint64_t> published_{0};     // the last frame published
};

// A snapshot on connect, then each frame's anchor events in order, each
// carrying the anchor as GET /api/v1/anchors/{id} shows it.
TEST_F(StreamTest, SnapshotThenTheEventsOfEachFrame) {
  Start(/*statics=*/2, /*transients=*/false);
  Play(3);
  StreamClient ws(server_->port());
  json snapshot = ws.ReadEvent();
  EXPECT_EQ(snapshot["type"], "snapshot");
  EXPECT_EQ(snapshot["frame"], 3);
  ASSERT_EQ(snapshot["anchors"].size(), 2u);
  EXPECT_EQ(snapshot["anchors"][0]["anchor_id"], "bowl-1");
  EXPECT_EQ(snapshot["actions"], json::array());

  Play(2);
  for (int frame = 4; frame <= 5; ++frame) {
    for (const char* id : {"bowl-1", "bowl-2"}) {
      json m = ws.ReadEvent();
      EXPECT_EQ(m["type"], "anchor.reacquired") << m;  // detections have no tracker: each frame re-acquires
      EXPECT_EQ(m["frame"], frame);
      EXPECT_EQ(m["anchor_id"], id);
      EXPECT_EQ(m["anchor"]["anchor_id"], id);
      EXPECT_EQ(m["anchor"]["observations"], frame);
    }
  }
  // The anchor in the last message is the REST one.
  client::Client http("127.0.0.1", server_->port());
  Result<client::Response> rest = http.Get("/api/v1/anchors/bowl-1");
  ASSERT_TRUE(rest.ok());
  EXPECT_EQ(rest->json()["observations"], 5);
}

// A client that connects first sees the acquisitions.
TEST_F(StreamTest, AcquisitionsArriveAsTheSourcePlays) {
  Start(2, false);
  StreamClient ws(server_->port());
  EXPECT_EQ(ws.ReadEvent()["anchors"], json::array());
  Play(1);
  json first = ws.ReadEvent(), second = ws.ReadEvent();
  EXPECT_EQ(first["type"], "anchor.acquired");
  EXPECT_EQ(first["anchor_id"], "bowl-1");
  EXPECT_EQ(first["frame"], 1);
  EXPECT_EQ(first["anchor"]["state"], "active");
  EXPECT_EQ(second["type"], "anchor.acquired");
  EXPECT_EQ(second["anchor_id"], "bowl-2");
}

// Subscribing narrows the stream by type and by anchor; unsubscribing
// removes; a bare subscribe gives everything again.
TEST_F(StreamTest, SubscribesByTypeAndByAnchor) {
  Start(3, false);
  Play(1);
  StreamClient ws(server_->port());
  EXPECT_EQ(ws.ReadEvent()["type"], "snapshot");

  ws.Write(R"({"type":"subscribe","types":["anchor.reacquired"],"anchors":["bowl-2"]})");
  EXPECT_EQ(ws.ReadEvent(), json({{"type", "subscribed"},
                                  {"types", {"anchor.reacquired"}},
                                  {"anchors", {"bowl-2"}},
                                  {"excluded_anchors", json::array()}}));
  Play(2);
  for (int frame = 2; frame <= 3; ++frame) {
    json m = ws.ReadEvent();
    EXPECT_EQ(m["type"], "anchor.reacquired");
    EXPECT_EQ(m["anchor_id"], "bowl-2");
    EXPECT_EQ(m["frame"], frame);
  }
  // Back to everything, then every anchor but bowl-1.
  ws.Write(R"({"type":"subscribe"})");
  EXPECT_EQ(ws.ReadEvent()["anchors"], nullptr);
  ws.Write(R"({"type":"unsubscribe","anchors":["bowl-1"]})");
  EXPECT_EQ(ws.ReadEvent()["excluded_anchors"], json({"bowl-1"}));
  Play(1);
  EXPECT_EQ(ws.ReadEvent()["anchor_id"], "bowl-2");
  EXPECT_EQ(ws.ReadEvent()["anchor_id"], "bowl-3");
  // No re-acquisitions at all: the next frame brings none, the subscription reply comes next.
  ws.Write(R"({"type":"unsubscribe","types":["anchor.reacquired","stats"]})");
  EXPECT_EQ(ws.ReadEvent()["types"].size(), 7u);
  Play(1);
  ws.Write(R"({"type":"subscribe","types":["anchor.reacquired"]})");
  json m = ws.ReadEvent();
  EXPECT_EQ(m["type"], "subscribed");
  EXPECT_EQ(m["types"].size(), 8u);
}

// Each bad client message gets an error message in the one error shape,
// naming the field, and the connection stays up.
TEST_F(StreamTest, BadMessagesGetAnErrorAndTheConnectionStays) {
  Start(1, false);
  StreamClient ws(server_->port());
  EXPECT_EQ(ws.ReadEvent()["type"], "snapshot");
  EXPECT_EQ(ws.ErrorFor("not json"), BadMessage("the message is not valid JSON", "/"));
  EXPECT_EQ(ws.ErrorFor("[1,2]"), BadMessage("the message must be a JSON object", "/"));
  EXPECT_EQ(ws.ErrorFor(R"({"types":[]})"), BadMessage("'type' must be \"subscribe\" or \"unsubscribe\"", "/type"));
  EXPECT_EQ(ws.ErrorFor(R"({"type":"dance"})"),
            BadMessage("type 'dance' is not \"subscribe\" or \"unsubscribe\"", "/type"));
  EXPECT_EQ(ws.ErrorFor(R"({"type":"subscribe","colour":"red"})"), BadMessage("unknown field 'colour'", "/colour"));
  EXPECT_EQ(ws.ErrorFor(R"({"type":"subscribe","types":"stats"})"),
            BadMessage("'types' must be an array of message types", "/types"));
  EXPECT_EQ(ws.ErrorFor(R"({"type":"subscribe","types":["stats","anchor.eaten"]})"),
            BadMessage("'anchor.eaten' is not a message type; use anchor.acquired, anchor.reacquired, "
                       "anchor.tracked, anchor.lost, anchor.deleted, anchor.merged, anchor.relabelled, "
                       "action.predicted, stats, camera",
                       "/types/1"));
  EXPECT_EQ(ws.ErrorFor(R"({"type":"subscribe","anchors":["NOT AN ID"]})"),
            BadMessage("'NOT AN ID' is not an anchor id (such as coffee-mug-1)", "/anchors/0"));
  EXPECT_EQ(ws.ErrorFor(R"({"type":"unsubscribe"})"), BadMessage("unsubscribe needs 'types' or 'anchors'", "/types"));
  // Found in review: a deeply nested entry was serialised recursively, and a
  // repeated key passed.
  EXPECT_EQ(ws.ErrorFor(R"({"type":"subscribe","types":[)" + std::string(5000, '[') + std::string(5000, ']') + "]}"),
            BadMessage("the message is not strict JSON (a key given twice, or nesting deeper than 64)", "/"));
  EXPECT_EQ(ws.ErrorFor(R"({"type":"subscribe","type":"unsubscribe"})"),
            BadMessage("the message is not strict JSON (a key given twice, or nesting deeper than 64)", "/"));
  EXPECT_EQ(ws.ErrorFor(R"({"type":"subscribe","types":[7]})"),
            BadMessage("a number is not a message type; use anchor.acquired, anchor.reacquired, "
                       "anchor.tracked, anchor.lost, anchor.deleted, anchor.merged, anchor.relabelled, "
                       "action.predicted, stats, camera",
                       "/types/0"));
  EXPECT_EQ(ws.ErrorFor("{}", /*binary=*/true),
            BadMessage("the stream takes JSON text messages, not binary ones", "/"));
  // Still up, and still streaming.
  Play(1);
  json m = ws.ReadEvent();
  EXPECT_EQ(m["type"], "anchor.acquired");
  EXPECT_EQ(m["anchor_id"], "bowl-1");
}

// A client that never reads neither slows the pipeline nor the other
// clients. While only replaceable messages pile up (continuous
// re-acquisitions of 20 standing objects), its queue is thinned and it stays connected; when 256 events
// that nothing replaces pile up behind it, it is dropped. The reading
// client gets every event all along, and HTTP keeps answering.
TEST_F(StreamTest, AStalledClientIsThinnedThenDroppedAndBlocksNoOne) {
  ServerOptions options;
  options.stream_send_buffer = 4096;  // so that the stalled client's backlog reaches its queue at once
  Start(/*statics=*/20, /*transients=*/true, options);
  StreamClient reader(server_->port());
  StreamClient stalled(server_->port(), /*receive_buffer=*/4096);
  EXPECT_EQ(reader.ReadEvent()["type"], "snapshot");

  // Every anchor event, in order, to the reader.
  std::size_t received = 0;
  auto read_all = [&] {
    while (received < anchor_events_.load()) {
      json m = reader.ReadEvent();
      if (m.is_null()) return;
      if (m["type"].get<std::string>().rfind("anchor.", 0) == 0) ++received;
    }
  };
  // The reader reads as the frames come, 5 at a time (the pipeline runs
  // at full rate; the reader must keep up to get every event).
  auto play_and_read = [&](int frames) {
    for (int i = 0; i < frames; i += 5) {
      Play(5);
      read_all();
    }
  };
  // 100 frames: 20 x 100 re-acquisitions, 100 acquisitions of a passing
  // cup and 75 deletions (2.5 s of frames later): fewer than 256 that
  // nothing replaces.
  play_and_read(100);
  EXPECT_EQ(received, anchor_events_.load());
  std::string page = Metrics();
  EXPECT_GT(Metric(page, "anchord_stream_messages_thinned_total"), 0) << page;
  EXPECT_EQ(Metric(page, "anchord_stream_clients_dropped_total"), 0) << page;
  EXPECT_EQ(Metric(page, "anchord_stream_clients"), 2);

  // 300 more acquisitions behind the stalled client: dropped.
  play_and_read(300);
  EXPECT_EQ(received, anchor_events_.load());
  for (int i = 0; i < 3000 && Metric(Metrics(), "anchord_stream_clients") != 1; ++i)
    std::this_thread::sleep_for(std::chrono::milliseconds(1));
  page = Metrics();
  EXPECT_EQ(Metric(page, "anchord_stream_clients_dropped_total"), 1) << page;
  EXPECT_EQ(Metric(page, "anchord_stream_clients"), 1) << page;
  client::Client http("127.0.0.1", server_->port());
  Result<client::Response> health = http.Get("/api/v1/health");
  ASSERT_TRUE(health.ok());
  EXPECT_EQ(health->status, 200);
}

// /api/v1/stream without an upgrade is a 400 naming the header.
TEST_F(StreamTest, PlainGetOfTheStreamIsAClearError) {
  Start(1, false);
  client::Client http("127.0.0.1", server_->port());
  Result<client::Response> r = http.Get("/api/v1/stream");
  ASSERT_TRUE(r.ok());
  EXPECT_EQ(r->status, 400);
  json body = r->json();
  body["error"].erase("request_id");
  EXPECT_EQ(body, json({{"error",
                         {{"code", 400},
                          {"status", "FAILED_PRECONDITION"},
                          {"message", "/api/v1/stream is a WebSocket: connect with an upgrade (Upgrade: websocket)"},
                          {"details", {{"field", "Upgrade"}}}}}}));
}

// GET /metrics: Prometheus text format 0.0.4, and its counters move.
TEST_F(StreamTest, MetricsAreInPrometheusFormatAndMove) {
  Start(2, false);
  Play(4);
  client::Client http("127.0.0.1", server_->port());
  ASSERT_TRUE(http.Get("/api/v1/health").ok());
  ASSERT_TRUE(http.Get("/api/v1/nowhere").ok());
  Result<client::Response> r = http.Get("/metrics");
  ASSERT_TRUE(r.ok());
  EXPECT_EQ(r->status, 200);
  EXPECT_EQ(r->headers["content-type"], "text/plain; version=0.0.4; charset=utf-8");
  const std::regex sample(R"([a-z_]+(\{[a-z_]+="[^"]*"(,[a-z_]+="[^"]*")*\})? -?[0-9.e+-]+)");
  const std::regex comment(R"(# (HELP [a-z_]+ .+|TYPE [a-z_]+ (counter|gauge|histogram)))");
  std::istringstream in(r->body);
  for (std::string line; std::getline(in, line);)
    EXPECT_TRUE(std::regex_match(line, sample) || std::regex_match(line, comment)) << line;
  const std::string& page = r->body;
  EXPECT_EQ(Metric(page, "anchord_frames_received_total"), 4);
  EXPECT_EQ(Metric(page, "anchord_anchors"), 2);
  EXPECT_EQ(Metric(page, "anchord_stream_clients"), 0);
  EXPECT_EQ(Metric(page, R"(anchord_http_requests_total{route="/api/v1/health",status="200"})"), 1);
  EXPECT_EQ(Metric(page, R"(anchord_http_requests_total{route="unmatched",status="404"})"), 1);
  EXPECT_EQ(Metric(page, R"(anchord_http_request_duration_seconds_count{route="/api/v1/health"})"), 1);
  EXPECT_EQ(Metric(page, R"(anchord_http_request_duration_seconds_bucket{route="/api/v1/health",le="+Inf"})"), 1);

  Play(3);
  StreamClient ws(server_->port());
  EXPECT_EQ(ws.ReadEvent()["type"], "snapshot");
  ASSERT_TRUE(http.Get("/api/v1/health").ok());
  const std::string later = Metrics();
  EXPECT_EQ(Metric(later, "anchord_frames_received_total"), 7);
  EXPECT_EQ(Metric(later, "anchord_stream_clients"), 1);
  EXPECT_EQ(Metric(later, "anchord_stream_clients_accepted_total"), 1);
  EXPECT_GE(Metric(later, "anchord_stream_messages_total"), 1);
  EXPECT_EQ(Metric(later, R"(anchord_http_requests_total{route="/api/v1/health",status="200"})"), 2);
  EXPECT_EQ(Metric(later, R"(anchord_http_requests_total{route="/metrics",status="200"})"), 1);
  EXPECT_EQ(Metric(later, R"(anchord_http_requests_total{route="/api/v1/stream",status="101"})"), 1);
}

}  // namespace
}  // namespace anchoring::server
