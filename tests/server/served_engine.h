// A real Engine behind a real Server on a loopback port, with its database
// in a fresh folder, for the API tests: one place that starts and stops
// them in order; and the scripted source and small action model that
// several API tests share.
#ifndef ANCHORING_TESTS_SERVER_SERVED_ENGINE_H_
#define ANCHORING_TESTS_SERVER_SERVED_ENGINE_H_

#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <functional>
#include <memory>
#include <random>
#include <string>

#include "anchoring/client/client.h"
#include "anchoring/learning/model.h"
#include "anchoring/server/server.h"

namespace anchoring::server {

// 30 frames at 10 Hz: a bowl standing at (0, 0, 1), a whisk moving 1 cm a frame along x.
class ScriptedDetections final : public sensor::FrameSource {
 public:
  Status Open() override { return OkStatus(); }
  Result<Frame> Next() override {
    if (next_ >= 30) return OutOfRangeError("end");
    Frame f;
    f.sequence = next_;
    f.stamp = TimeFromSeconds(next_ * 0.1);
    auto box = [](Eigen::Vector3f c, float half) { return AlignedBox3{c.array() - half, c.array() + half}; };
    f.detections.push_back({"bowl", 1.0f, box({0, 0, 1}, 0.08f), "bowl_1"});
    f.detections.push_back({"whisk", 0.9f, box({0.3f + 0.01f * next_, 0, 1}, 0.05f), "whisk_1"});
    ++next_;
    return f;
  }
  std::string description() const override { return "scripted"; }

 private:
  int next_ = 0;
};

// 5 organized 32x24 frames at 10 Hz with a colour gradient and no depth: a
// camera that sees nothing, for the camera image (no percepts, no anchors).
class PaintedFrames final : public sensor::FrameSource {
 public:
  Status Open() override { return OkStatus(); }
  Result<Frame> Next() override {
    if (next_ >= 5) return OutOfRangeError("end");
    Frame f = Frame::Organized(32, 24, Intrinsics{});
    f.sequence = next_;
    f.stamp = TimeFromSeconds(next_ * 0.1);
    for (int v = 0; v < f.height; ++v)
      for (int u = 0; u < f.width; ++u)
        f.colors[static_cast<std::size_t>(v) * f.width + u] = {static_cast<std::uint8_t>(8 * u),
                                                               static_cast<std::uint8_t>(10 * v), 128};
    ++next_;
    return f;
  }
  std::string description() const override { return "painted"; }

 private:
  int next_ = 0;
};

// A small LSTM fitted briefly on random 12-wide (pos+vel) sequences: the
// plumbing is under test here, not the model (tests/engine/learning).
inline std::shared_ptr<const learning::LoadedModel> SmallActionModel() {
  std::mt19937 rng(5);
  std::normal_distribution<float> noise;
  std::vector<learning::Sequence> data;
  for (int i = 0; i < 10; ++i) {
    learning::Sequence s;
    s.label = i % 5;
    s.x = Eigen::MatrixXf::NullaryExpr(20, 12, [&] { return noise(rng) + 0.3f * s.label; });
    data.push_back(std::move(s));
  }
  auto loaded = std::make_shared<learning::LoadedModel>();
  loaded->model = std::move(learning::MakeModel("lstm")).value();
  learning::FitOptions fit;
  fit.max_epochs = 2;
  EXPECT_TRUE(loaded->model->Fit(data, data, 5, fit).ok());
  loaded->classes = {"pour", "put", "stir", "grate", "slice"};
  loaded->preprocessing.mean = Eigen::VectorXf::Zero(12);
  loaded->preprocessing.stddev = Eigen::VectorXf::Constant(12, 0.05f);
  return loaded;
}

class ServedEngine {
 public:
  /// A fresh folder named after the test.
  explicit ServedEngine(const std::string& name)
      : dir_(std::filesystem::temp_directory_path() / ("anchord_" + name + "_" + std::to_string(::getpid()))) {
    std::filesystem::remove_all(dir_);
    std::filesystem::create_directories(dir_);
  }
  ~ServedEngine() {
    if (server_) server_->Stop();
    if (engine_) engine_->Stop();
    engine_.reset();
    std::filesystem::remove_all(dir_);
  }
  ServedEngine(const ServedEngine&) = delete;
  ServedEngine& operator=(const ServedEngine&) = delete;

  /// The database file in the folder.
  std::string db() const { return (dir_ / "anchord.db").string(); }

  /// Opens the engine on `source`, serves it (with `server_options` on an
  /// ephemeral loopback port, and `extra_routes` after the API's), starts it,
  /// and waits until the source has ended and the history is committed.
  Status Start(std::unique_ptr<sensor::FrameSource> source, pipeline::EngineOptions options, Clock& clock,
               ServerOptions server_options = {}, std::function<void(Router&)> extra_routes = {}) {
    options.log_stats = false;
    ANCHORING_ASSIGN_OR_RETURN(engine_, pipeline::Engine::Open(std::move(source), options, clock));
    server_options.port = 0;
    server_ = std::make_unique<Server>(server_options, *engine_, std::move(extra_routes));
    ANCHORING_RETURN_IF_ERROR(server_->Start());
    engine_->Start();
    if (!engine_->WaitForSourceEnd(std::chrono::seconds(10))) return DeadlineExceededError("the source did not end");
    ANCHORING_RETURN_IF_ERROR(engine_->FlushHistory());
    client_ = std::make_unique<client::Client>("127.0.0.1", server_->port());
    return OkStatus();
  }

  /// Any method with a raw body (a POST's JSON, or bytes that are not),
  /// expecting `want_status`; an empty response when the request failed.
  client::Response Send(const std::string& method, const std::string& target, const std::string& body,
                        int want_status) {
    Result<client::Response> r = client_->Request(method, target, body, {{"Content-Type", "application/json"}});
    EXPECT_TRUE(r.ok()) << r.status();
    if (!r.ok()) return {};
    EXPECT_EQ(r->status, want_status) << method << " " << target << " " << body << ": " << r->body;
    return *r;
  }

  /// GET, expecting `want_status`; an empty response when the request failed.
  client::Response Get(const std::string& target, int want_status = 200) {
    Result<client::Response> r = client_->Get(target);
    EXPECT_TRUE(r.ok()) << r.status();
    if (!r.ok()) return {};
    EXPECT_EQ(r->status, want_status) << target << ": " << r->body;
    return *r;
  }

  pipeline::Engine& engine() { return *engine_; }
  Server& server() { return *server_; }
  std::uint16_t port() const { return server_->port(); }

 private:
  std::filesystem::path dir_;
  std::unique_ptr<pipeline::Engine> engine_;
  std::unique_ptr<Server> server_;
  std::unique_ptr<client::Client> client_;
};

}  // namespace anchoring::server

#endif  // ANCHORING_TESTS_SERVER_SERVED_ENGINE_H_
