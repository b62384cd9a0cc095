// A real Engine behind a real Server on a loopback port, with its database
// in a fresh folder, for the API tests: one place that starts and stops
// them in order.
#ifndef ANCHORING_TESTS_SERVER_SERVED_ENGINE_H_
#define ANCHORING_TESTS_SERVER_SERVED_ENGINE_H_

#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <functional>
#include <memory>
#include <string>

#include "anchoring/client/client.h"
#include "anchoring/server/server.h"

namespace anchoring::server {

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
