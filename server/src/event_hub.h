// EventHub: fans the engine's per-frame events out to the WebSocket
// sessions of /api/v1/stream (Beast chat-multi's shared_state).
//
// Inputs:  EngineEvent, from the engine's listener on the pipeline thread;
//          there the hub only copies the event into a shared_ptr and posts
//          it to its strand, so the pipeline never waits for the network.
// Outputs: each frame's messages (stream_codec.h), serialised once on the
//          hub's strand and handed to every session as one batch; a stats
//          message once a second; a camera message (the frame's JPEG and
//          boxes) at most kCameraMessageRate a second, encoded only while
//          some session subscribed to "camera".
// Threads: Join/Leave/clients() are thread-safe. The session list is copied
//          (weak pointers) under the mutex and the batch is handed over
//          without holding it; each session queues and writes on its own
//          strand, so a slow client slows no one else.
#ifndef ANCHORING_SERVER_SRC_EVENT_HUB_H_
#define ANCHORING_SERVER_SRC_EVENT_HUB_H_

#include <boost/asio/io_context.hpp>
#include <boost/asio/steady_timer.hpp>
#include <boost/asio/strand.hpp>
#include <cstdint>
#include <map>
#include <memory>
#include <mutex>
#include <vector>

#include "anchoring/pipeline/engine.h"
#include "camera_jpeg.h"
#include "metrics.h"
#include "stream_codec.h"

namespace anchoring::server {

class WebSocketSession;

using StreamBatch = std::shared_ptr<const std::vector<StreamMessagePtr>>;

class EventHub : public std::enable_shared_from_this<EventHub> {
 public:
  EventHub(boost::asio::io_context& ioc, pipeline::Engine& engine, Metrics& metrics, CameraJpeg& jpeg);

  /// Subscribes to the engine and starts the once-a-second stats.
  void Start();
  /// Unsubscribes (no frame is posted after it returns), stops the stats
  /// and closes every session with 1001 "going away". Idempotent.
  void Stop();

  /// Adds a session; returns the snapshot it must send first. The snapshot
  /// is the state after the last frame the hub fanned out, taken under the
  /// same lock as the join, so the session's first batch is the next frame.
  StreamMessagePtr Join(const std::shared_ptr<WebSocketSession>& session);
  void Leave(const WebSocketSession* session);
  std::size_t clients() const;

 private:
  void OnFrame(std::shared_ptr<const pipeline::EngineEvent> event);  // on strand_
  void Fanout(const StreamBatch& batch);
  void DoStats();
  void OnStats(boost::system::error_code ec);

  boost::asio::strand<boost::asio::io_context::executor_type> strand_;
  pipeline::Engine& engine_;
  Metrics& metrics_;
  CameraJpeg& jpeg_;
  std::chrono::steady_clock::time_point next_camera_{};  // on strand_: when the next camera message may go
  std::uint64_t last_camera_frame_ = 0;                   // on strand_
  boost::asio::steady_timer stats_timer_;
  std::uint64_t listener_ = 0;  // the engine subscription; 0 when none

  mutable std::mutex mutex_;  // guards sessions_ and the latest_* state
  std::map<const WebSocketSession*, std::weak_ptr<WebSocketSession>> sessions_;
  std::uint64_t latest_frame_ = 0;
  std::shared_ptr<const anchors::AnchorSet> latest_anchors_;
  std::shared_ptr<const pipeline::ActionsSnapshot> latest_actions_;
  bool stopped_ = false;
};

}  // namespace anchoring::server

#endif  // ANCHORING_SERVER_SRC_EVENT_HUB_H_
