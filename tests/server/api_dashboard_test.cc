// What the web dashboard (issue 9) needs from the server, on a real socket:
// its static files at / from the web root (and nothing else of the disk),
// the camera image over REST and over the stream (only to clients that ask),
// and the stats that tell a dashboard the camera is down.
#include <gtest/gtest.h>

#include <sys/stat.h>

#include <filesystem>
#include <fstream>
#include <thread>

#include "anchoring/pipeline/source_factory.h"
#include "served_engine.h"
#include "stream_client.h"
#include "stream_codec.h"

namespace anchoring::server {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;

void WriteFile(const fs::path& path, const std::string& text) {
  fs::create_directories(path.parent_path());
  std::ofstream(path, std::ios::binary) << text;
}

std::string Base64Decode(const std::string& text) {
  static const std::string kAlphabet = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
  std::string out;
  unsigned bits = 0;
  int count = 0;
  for (char c : text) {
    if (c == '=') break;
    const auto i = kAlphabet.find(c);
    if (i == std::string::npos) return "<not base64>";
    bits = (bits << 6) | static_cast<unsigned>(i);
    count += 6;
    if (count >= 8) {
      count -= 8;
      out += static_cast<char>((bits >> count) & 0xFF);
    }
  }
  return out;
}

TEST(Base64Test, Rfc4648Vectors) {
  EXPECT_EQ(Base64(""), "");
  EXPECT_EQ(Base64("f"), "Zg==");
  EXPECT_EQ(Base64("fo"), "Zm8=");
  EXPECT_EQ(Base64("foo"), "Zm9v");
  EXPECT_EQ(Base64("foob"), "Zm9vYg==");
  EXPECT_EQ(Base64("fooba"), "Zm9vYmE=");
  EXPECT_EQ(Base64("foobar"), "Zm9vYmFy");
  const std::string bytes = {'\xff', '\xd8', '\x00', '\x80', '\x7f'};
  EXPECT_EQ(Base64Decode(Base64(bytes)), bytes);
}

class StaticFilesTest : public ::testing::Test {
 protected:
  void SetUp() override {
    root_ = fs::temp_directory_path() / ("anchord_web_" + std::to_string(::getpid()));
    fs::remove_all(root_);
    WriteFile(root_ / "web" / "index.html", "<!doctype html><title>anchord</title>");
    WriteFile(root_ / "web" / "app.js", "export const x = 1;\n");
    WriteFile(root_ / "web" / "style.css", "body{}");
    WriteFile(root_ / "web" / "parts" / "map.js", "export {};");
    WriteFile(root_ / "web" / ".env", "TOKEN=secret");
    WriteFile(root_ / "web" / ".git" / "config", "[core]");
    WriteFile(root_ / "outside.txt", "outside the web root");
    fs::create_directories(root_ / "web" / "empty");
    fs::create_symlink(root_ / "outside.txt", root_ / "web" / "link.txt");
    fs::create_symlink(root_ / "web" / "app.js", root_ / "web" / "alias.js");  // inside: served
    fs::create_symlink(root_ / "web" / ".env", root_ / "web" / "env.txt");     // a dotfile by another name
    fs::create_directories(root_ / "web" / ".hidden");
    WriteFile(root_ / "web" / ".hidden" / "x.js", "secret");
    fs::create_directory_symlink(root_ / "web" / ".hidden", root_ / "web" / "vis");
    ASSERT_EQ(::mkfifo((root_ / "web" / "pipe.js").c_str(), 0600), 0);  // would block a read
    WriteFile(root_ / "web" / "UP.JS", "export {};");
  }
  void TearDown() override { fs::remove_all(root_); }
  void Serve(const std::string& web_root) {
    ServerOptions options;
    options.web_root = web_root;
    pipeline::EngineOptions engine_options;
    engine_options.db_path = served_.db();
    ASSERT_TRUE(served_.Start(std::make_unique<ScriptedDetections>(), engine_options, clock_, options).ok());
  }
  // The JSON 404 of a path, checked for its shape; the response for more checks.
  client::Response NotFound(const std::string& target) {
    client::Response r = served_.Get(target, 404);
    EXPECT_EQ(r.headers["content-type"], "application/json") << target;
    EXPECT_EQ(r.json()["error"]["status"], "NOT_FOUND") << target << ": " << r.body;
    EXPECT_EQ(r.body.find("secret"), std::string::npos);
    EXPECT_EQ(r.body.find("outside the web root"), std::string::npos);
    return r;
  }

  fs::path root_;
  FakeClock clock_{TimeFromSeconds(1'800'000'000.0)};
  ServedEngine served_{"static_files"};
};

TEST_F(StaticFilesTest, ServesTheWebRootAtTheTop) {
  Serve((root_ / "web").string());
  client::Response index = served_.Get("/");
  EXPECT_EQ(index.body, "<!doctype html><title>anchord</title>");
  EXPECT_EQ(index.headers["content-type"], "text/html; charset=utf-8");
  EXPECT_EQ(index.headers["cache-control"], "no-cache");
  EXPECT_EQ(index.headers["x-content-type-options"], "nosniff");
  // Same origin only: nothing can load from a CDN.
  EXPECT_EQ(index.headers["content-security-policy"].rfind("default-src 'self'; script-src 'self';", 0), 0u)
      << index.headers["content-security-policy"];
  EXPECT_EQ(served_.Get("/index.html").body, index.body);
  EXPECT_EQ(served_.Get("/app.js").headers["content-type"], "text/javascript; charset=utf-8");
  EXPECT_EQ(served_.Get("/style.css").headers["content-type"], "text/css; charset=utf-8");
  EXPECT_EQ(served_.Get("/parts/map.js").body, "export {};");
  EXPECT_EQ(served_.Get("/alias.js").body, "export const x = 1;\n");
  EXPECT_EQ(served_.Get("/UP.JS").headers["content-type"], "text/javascript; charset=utf-8");
  EXPECT_EQ(served_.Get("/app.js?v=2").body, "export const x = 1;\n");  // cache-busting queries are fine
  // The API is still the API.
  EXPECT_EQ(served_.Get("/api/v1/health").json()["status"], "ok");
}

TEST_F(StaticFilesTest, NothingElseOfTheDisk) {
  Serve((root_ / "web").string());
  EXPECT_EQ(NotFound("/.env").json()["error"]["details"]["path"], "/.env");
  NotFound("/.git/config");
  NotFound("/parts/.hidden.js");
  NotFound("/link.txt");  // a symlink out of the web root
  NotFound("/env.txt");   // a symlink to a dotfile
  NotFound("/vis/x.js");  // through a symlink to a dot folder
  NotFound("/pipe.js");   // a FIFO: refused at once, not read
  NotFound("/empty");     // folders: no listing, no index
  NotFound("/empty/");
  NotFound("/missing.js");
  NotFound("/app.js/");
  NotFound("/parts//map.js");
  NotFound("/app.js%5C..%5Coutside.txt");  // backslashes
  for (const char* target : {"/../outside.txt", "/parts/../../outside.txt", "/%2e%2e/outside.txt", "/%2E%2E%2Foutside.txt"}) {
    client::Response r = served_.Get(target, 400);
    EXPECT_EQ(r.body.find("outside the web root"), std::string::npos) << target;
  }
  // Unknown API paths keep the API's 404, and writes to files are no route.
  EXPECT_EQ(NotFound("/api/v1/dashboard").json()["error"]["message"], "no route for /api/v1/dashboard");
  EXPECT_EQ(served_.Send("POST", "/index.html", "{}", 404).json()["error"]["message"], "no route for /index.html");
  EXPECT_EQ(served_.Get("/api/v1/health").json()["status"], "ok");
}

TEST_F(StaticFilesTest, WithoutAWebRootThereAreNoFiles) {
  Serve("");
  EXPECT_EQ(NotFound("/").json()["error"]["message"], "no route for /");
  EXPECT_EQ(NotFound("/app.js").json()["error"]["message"], "no route for /app.js");
}

TEST_F(StaticFilesTest, AMissingWebRootIsAClearNotFound) {
  Serve((root_ / "gone").string());
  EXPECT_EQ(NotFound("/").json()["error"]["message"],
            "no file for /: the dashboard's folder " + (root_ / "gone").string() +
                " is missing (anchord serve --web-root DIR)");
}

// The camera on the simulated kitchen: real perception renders and segments
// organized frames, paced at 30 Hz.
class CameraTest : public ::testing::Test {
 protected:
  void SetUp() override {
    Result<std::unique_ptr<sensor::FrameSource>> source = pipeline::MakeFrameSource("sim:stir", {}, 2);
    ASSERT_TRUE(source.ok()) << source.status();
    pipeline::EngineOptions options;
    options.log_stats = false;
    Result<std::unique_ptr<pipeline::Engine>> engine = pipeline::Engine::Open(std::move(source).value(), options, clock_);
    ASSERT_TRUE(engine.ok()) << engine.status();
    engine_ = std::move(engine).value();
    ServerOptions server_options;
    server_options.port = 0;
    server_ = std::make_unique<Server>(server_options, *engine_);
    ASSERT_TRUE(server_->Start().ok());
    engine_->Start();
  }
  void TearDown() override {
    if (server_) server_->Stop();
    if (engine_) engine_->Stop();
  }
  void WaitForFrames(std::uint64_t n) {
    for (int i = 0; i < 1000 && engine_->status().frames_received < n; ++i)
      std::this_thread::sleep_for(std::chrono::milliseconds(10));
    ASSERT_GE(engine_->status().frames_received, n);
  }

  SystemClock clock_;
  std::unique_ptr<pipeline::Engine> engine_;
  std::unique_ptr<Server> server_;
};

TEST_F(CameraTest, TheLastImageIsAJpegOverRest) {
  WaitForFrames(3);
  client::Client http("127.0.0.1", server_->port());
  Result<client::Response> r = http.Get("/api/v1/camera.jpg");
  ASSERT_TRUE(r.ok()) << r.status();
  ASSERT_EQ(r->status, 200) << r->body;
  EXPECT_EQ(r->headers["content-type"], "image/jpeg");
  EXPECT_EQ(r->headers["cache-control"], "no-store");
  EXPECT_GE(std::stoull(r->headers["x-anchord-frame"]), 3u);
  ASSERT_GT(r->body.size(), 1000u);
  EXPECT_EQ(r->body.substr(0, 2), "\xff\xd8");
  EXPECT_EQ(r->body.substr(r->body.size() - 2), "\xff\xd9");
  Result<client::Response> bad = http.Get("/api/v1/camera.jpg?quality=5");
  ASSERT_TRUE(bad.ok());
  EXPECT_EQ(bad->status, 400);
}

TEST_F(CameraTest, CameraMessagesOnlyForClientsThatAsk) {
  WaitForFrames(1);
  StreamClient ws(server_->port());
  EXPECT_EQ(ws.Read()["type"], "snapshot");
  // By default: every type but camera, so an existing client sees no change.
  for (int i = 0; i < 40; ++i) ASSERT_NE(ws.Read()["type"], "camera");
  ws.Write(R"({"type":"subscribe","types":["camera","stats"]})");
  json m = json::object();
  for (int i = 0; i < 200 && m.value("type", "") != "subscribed"; ++i) m = ws.Read();
  EXPECT_EQ(m["types"], json({"stats", "camera"}));
  // Camera messages, at most 10 a second, each the frame's JPEG and boxes;
  // and stats that say the camera is up.
  int cameras = 0;
  json camera, stats;
  const auto start = std::chrono::steady_clock::now();
  while (std::chrono::steady_clock::now() - start < std::chrono::milliseconds(2500)) {
    json next = ws.Read();
    if (next.is_null()) break;
    if (next["type"] == "camera") {
      ++cameras;
      camera = next;
    } else if (next["type"] == "stats") {
      stats = next;
    } else {
      ADD_FAILURE() << "not subscribed to " << next["type"];
    }
  }
  EXPECT_GE(cameras, 5);
  EXPECT_LE(cameras, 32);  // 10 a second for 2.5 s, plus those queued before and a catch-up after a stall
  ASSERT_TRUE(camera.is_object());
  EXPECT_EQ(camera["width"], 640);
  EXPECT_EQ(camera["height"], 480);
  EXPECT_GT(camera["frame"].get<std::uint64_t>(), 0u);
  const std::string jpeg = Base64Decode(camera["jpeg"].get<std::string>());
  ASSERT_GT(jpeg.size(), 1000u);
  EXPECT_EQ(jpeg.substr(0, 2), "\xff\xd8");
  ASSERT_TRUE(camera["boxes"].is_array());
  ASSERT_FALSE(camera["boxes"].empty());
  for (const json& b : camera["boxes"]) {
    EXPECT_TRUE(b["anchor_id"].is_string());
    EXPECT_TRUE(b["category"].is_string());
    EXPECT_GT(b["width"].get<int>(), 0);
    EXPECT_GT(b["height"].get<int>(), 0);
  }
  ASSERT_TRUE(stats.is_object()) << "a stats message within 2.5 s";
  EXPECT_EQ(stats["source_state"], "running");
  EXPECT_FALSE(stats.contains("source_error"));
  EXPECT_LT(stats["last_frame_age_s"].get<double>(), 1.0);
  ASSERT_TRUE(stats["table"].is_array());
  ASSERT_EQ(stats["table"].size(), 4u);
  // Unsubscribed, it stops.
  ws.Write(R"({"type":"unsubscribe","types":["camera"]})");
  m = json::object();
  for (int i = 0; i < 200 && m.value("type", "") != "subscribed"; ++i) m = ws.Read();
  EXPECT_EQ(m["types"], json({"stats"}));
  // Found with the dashboard: a client back on the default types that asks
  // for the camera alone keeps the anchors (opt-in types add, never narrow).
  StreamClient fresh(server_->port());
  EXPECT_EQ(fresh.Read()["type"], "snapshot");
  fresh.Write(R"({"type":"subscribe","types":["camera"]})");
  m = json::object();
  for (int i = 0; i < 200 && m.value("type", "") != "subscribed"; ++i) m = fresh.Read();
  EXPECT_EQ(m["types"], json({"anchor.acquired", "anchor.reacquired", "anchor.tracked", "anchor.lost", "anchor.deleted",
                              "anchor.merged", "anchor.relabelled", "action.predicted", "stats", "camera"}));
}

TEST(CameraWithoutImagesTest, ASourceOfDetectionsHasNoImage) {
  ServedEngine served("camera_none");
  FakeClock clock{TimeFromSeconds(1'800'000'000.0)};
  const pipeline::EngineOptions defaults;
  ASSERT_TRUE(served.Start(std::make_unique<ScriptedDetections>(), defaults, clock).ok());
  const json error = served.Get("/api/v1/camera.jpg", 503).json()["error"];
  EXPECT_EQ(error["status"], "UNAVAILABLE");
  EXPECT_EQ(error["message"],
            "the source gives no image (0x0 frames without pixels, such as external detections)");
}

}  // namespace
}  // namespace anchoring::server
