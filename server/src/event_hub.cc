#include "event_hub.h"

#include <boost/asio/post.hpp>

#include "anchoring/core/log.h"

#include "websocket_session.h"

namespace anchoring::server {

namespace net = boost::asio;

EventHub::EventHub(net::io_context& ioc, pipeline::Engine& engine, Metrics& metrics, CameraJpeg& jpeg)
    : strand_(net::make_strand(ioc)),
      engine_(engine),
      metrics_(metrics),
      jpeg_(jpeg),
      stats_timer_(strand_),
      latest_frame_(engine.status().frames_received),
      latest_anchors_(engine.anchors()),
      latest_actions_(engine.actions()) {}

void EventHub::Start() {
  // The listener holds a weak pointer: a frame posted while the server
  // stops finds no hub and is dropped.
  std::weak_ptr<EventHub> weak = weak_from_this();
  listener_ = engine_.Subscribe([weak, strand = strand_](const pipeline::EngineEvent& event) {
    auto copy = std::make_shared<const pipeline::EngineEvent>(event);
    net::post(strand, [weak, copy = std::move(copy)] {
      if (auto self = weak.lock()) self->OnFrame(copy);
    });
  });
  net::post(strand_, [self = shared_from_this()] { self->DoStats(); });
}

void EventHub::Stop() {
  if (listener_ != 0) {
    engine_.Unsubscribe(listener_);
    listener_ = 0;
  }
  std::vector<std::shared_ptr<WebSocketSession>> sessions;
  {
    std::lock_guard lock(mutex_);
    stopped_ = true;
    for (const auto& [key, weak] : sessions_)
      if (auto s = weak.lock()) sessions.push_back(std::move(s));
  }
  net::post(strand_, [self = shared_from_this()] { self->stats_timer_.cancel(); });
  for (const auto& s : sessions) s->Close();
}

StreamMessagePtr EventHub::Join(const std::shared_ptr<WebSocketSession>& session) {
  std::lock_guard lock(mutex_);
  if (stopped_) return nullptr;
  sessions_[session.get()] = session;
  return SnapshotMessage(latest_frame_, *latest_anchors_, *latest_actions_);
}

void EventHub::Leave(const WebSocketSession* session) {
  std::lock_guard lock(mutex_);
  sessions_.erase(session);
}

std::size_t EventHub::clients() const {
  std::lock_guard lock(mutex_);
  return sessions_.size();
}

void EventHub::OnFrame(std::shared_ptr<const pipeline::EngineEvent> event) {
  // Serialised once here, shared by every client.
  const pipeline::ActionsSnapshot* previous;
  {
    std::lock_guard lock(mutex_);
    previous = latest_actions_.get();
  }
  std::vector<StreamMessagePtr> messages = FrameMessages(*event, previous);
  std::vector<std::weak_ptr<WebSocketSession>> sessions;
  {
    std::lock_guard lock(mutex_);
    latest_frame_ = event->frame;
    if (event->anchors) latest_anchors_ = event->anchors;
    if (event->actions) latest_actions_ = event->actions;
    sessions.reserve(sessions_.size());
    for (const auto& [key, weak] : sessions_) sessions.push_back(weak);
  }
  // The camera image: only for sessions that asked, and at most
  // kCameraMessageRate a second whatever the frame rate. The newest view,
  // not this event's: a hub that fell behind sends the latest image, and
  // queued events hold no pixels.
  const auto now = std::chrono::steady_clock::now();
  if (now >= next_camera_) {
    bool wanted = false;
    for (const auto& weak : sessions)
      if (auto s = weak.lock(); s && s->wants_camera()) wanted = true;
    const std::shared_ptr<const pipeline::CameraView> view = wanted ? engine_.camera() : nullptr;
    if (view && !view->pixels.empty() && view->frame != last_camera_frame_) {
      Result<std::shared_ptr<const std::string>> jpeg = jpeg_.Encode(*view);
      if (jpeg.ok()) {
        messages.push_back(CameraMessage(*view, **jpeg));
        last_camera_frame_ = view->frame;
        // Every 1/kCameraMessageRate s on average, whatever the frame period
        // (a grid of deadlines; the first frame at or after one sends), and
        // no burst after a stall: the next deadline is at least half a period away.
        const auto period = std::chrono::duration_cast<std::chrono::steady_clock::duration>(
            std::chrono::duration<double>(1.0 / kCameraMessageRate));
        next_camera_ = std::max(next_camera_ + period, now + period / 2);
      } else {
        LOG_WARNING << "stream: no camera image for frame " << view->frame << ": " << jpeg.status();
      }
    }
  }
  if (messages.empty()) return;
  auto batch = std::make_shared<const std::vector<StreamMessagePtr>>(std::move(messages));
  for (const auto& weak : sessions)
    if (auto s = weak.lock()) s->Send(batch);
}

void EventHub::Fanout(const StreamBatch& batch) {
  std::vector<std::weak_ptr<WebSocketSession>> sessions;
  {
    std::lock_guard lock(mutex_);
    for (const auto& [key, weak] : sessions_) sessions.push_back(weak);
  }
  for (const auto& weak : sessions)
    if (auto s = weak.lock()) s->Send(batch);
}

void EventHub::DoStats() {
  stats_timer_.expires_after(std::chrono::seconds(1));
  stats_timer_.async_wait([self = shared_from_this()](boost::system::error_code ec) { self->OnStats(ec); });
}

void EventHub::OnStats(boost::system::error_code ec) {
  if (ec) return;  // cancelled by Stop()
  {
    std::lock_guard lock(mutex_);
    if (stopped_) return;
  }
  Fanout(std::make_shared<const std::vector<StreamMessagePtr>>(
      std::vector<StreamMessagePtr>{StatsMessage(engine_.status(), clients(), SystemClock().Now())}));
  DoStats();
}

}  // namespace anchoring::server
