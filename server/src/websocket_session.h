// One client of the WebSocket stream /api/v1/stream (README.md, API: the
// stream), upgraded from an HttpSession (Beast chat-multi's
// websocket_session).
//
// On connect it joins the EventHub and sends a snapshot; then every batch
// the hub hands it, filtered by the client's subscription. Client messages
// are {"type": "subscribe"|"unsubscribe", "types": [...], "anchors": [...]};
// a bad one gets {"type": "error", "error": {...}} in the one error shape and
// the connection stays up.
//
// Slow clients (the bounded queue): the queue holds at most
// ServerOptions::stream_queue_limit messages (256). When a new message
// would pass the bound, the queue is thinned first: of the messages that a
// newer one makes redundant (anchor.tracked and continuous re-acquires per
// anchor, action.predicted per action, stats) only the newest stays. Only
// when the bound is still passed, which takes that many unthinnable events
// (acquired, lost, deleted, ...) behind one client, is the client dropped
// with close code 1008 "too slow". A client that reads nothing at all is
// also closed by the idle timeout (no pong to our pings for
// kStreamIdleTimeout, 60 s).
// Threads: Send() and Close() may be called from any thread; everything
// else runs on the session's strand. Lives in shared_ptrs held by its
// pending operations and (weakly) by the hub.
#ifndef ANCHORING_SERVER_SRC_WEBSOCKET_SESSION_H_
#define ANCHORING_SERVER_SRC_WEBSOCKET_SESSION_H_

#include <atomic>
#include <bitset>
#include <boost/asio/ip/tcp.hpp>
#include <boost/asio/steady_timer.hpp>
#include <boost/beast/core.hpp>
#include <boost/beast/http.hpp>
#include <boost/beast/websocket.hpp>
#include <deque>
#include <memory>
#include <set>
#include <string>

#include "event_hub.h"
#include "shared_state.h"

namespace anchoring::server {

inline constexpr const char* kStreamPath = "/api/v1/stream";
inline constexpr std::chrono::seconds kStreamIdleTimeout{60};
inline constexpr std::size_t kStreamMessageLimit = 64 * 1024;  // bytes of one client message

class WebSocketSession : public std::enable_shared_from_this<WebSocketSession> {
 public:
  WebSocketSession(boost::asio::ip::tcp::socket&& socket, std::shared_ptr<SharedState> state);
  ~WebSocketSession();

  /// Accepts the upgrade request that the HttpSession read.
  void Run(boost::beast::http::request<boost::beast::http::string_body> request);
  /// Queues a batch (thread-safe; posts to the strand).
  void Send(StreamBatch batch);
  /// Closes with 1001 "going away" (thread-safe).
  void Close();
  /// Whether the client subscribed to "camera" (thread-safe).
  bool wants_camera() const { return wants_camera_.load(std::memory_order_relaxed); }

 private:
  void OnAccept(boost::beast::error_code ec);
  void DoRead();
  void OnRead(boost::beast::error_code ec, std::size_t bytes);
  void HandleClientMessage(const std::string& text);
  void Enqueue(StreamMessagePtr message);
  void EnqueueText(std::string type, std::string text);
  void DoWrite();
  void OnWrite(boost::beast::error_code ec, std::size_t bytes);
  void Drop(const std::string& reason);
  bool Wanted(const StreamMessage& message) const;
  std::string SubscriptionText() const;

  boost::beast::websocket::stream<boost::beast::tcp_stream> ws_;
  boost::beast::flat_buffer buffer_;
  std::shared_ptr<SharedState> state_;
  std::deque<StreamMessagePtr> queue_;  // front: being written
  bool writing_ = false;
  bool accepted_ = false;
  bool closing_ = false;
  boost::asio::steady_timer close_timer_;  // a close that cannot be sent (the client reads nothing) ends the socket

  // The subscription. Types: a bit per kStreamTypes entry, all set at first.
  // Anchors: every anchor but `excluded_` (all_anchors_), or only `included_`.
  StreamTypeSet types_;
  std::atomic<bool> wants_camera_{false};  // types_ has "camera"; read by the hub
  bool all_anchors_ = true;
  std::set<std::string> included_, excluded_;
};

}  // namespace anchoring::server

#endif  // ANCHORING_SERVER_SRC_WEBSOCKET_SESSION_H_
