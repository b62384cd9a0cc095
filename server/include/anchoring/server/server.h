// Server: anchord's HTTP API and its WebSocket stream on Boost.Beast.
//
// Shaped like Beast's chat-multi example: a Listener accepts connections and
// starts one HttpSession each; sessions route requests to handlers, which are
// one line of glue over the Engine's thread-safe queries. A failure is always a
// JSON response in the one error shape (README.md, API), never an exception in
// the event loop.
// Threads: Start() runs the io_context on `threads` threads; Stop() closes the
// listener and all sessions and joins them. Thread-safe.
#ifndef ANCHORING_SERVER_SERVER_H_
#define ANCHORING_SERVER_SERVER_H_

#include <cstdint>
#include <memory>
#include <string>

#include "anchoring/core/status.h"
#include "anchoring/pipeline/engine.h"

namespace anchoring::server {

struct ServerOptions {
  std::string bind_address = "127.0.0.1";  // loopback unless told otherwise
  std::uint16_t port = 8080;               // 0 picks a free port (tests)
  int threads = 1;
  std::size_t body_limit = 1 << 20;        // bytes; larger bodies get 413
  int read_timeout_s = 10;                 // headers and body must arrive within this
  /// The WebSocket stream's bound per client, in messages (websocket_session.h:
  /// a slow client's queue is thinned first, and the client dropped only
  /// when the bound is still passed).
  std::size_t stream_queue_limit = 256;
  /// SO_SNDBUF of stream sockets in bytes; 0 keeps the kernel's (auto-tuned,
  /// up to megabytes). Tests make it small so that a stalled client's
  /// backlog reaches the queue at once.
  int stream_send_buffer = 0;
  std::string version = "0.0.0";
};

class Server {
 public:
  /// `engine` outlives the server; reads use its const queries, writes its commands.
  Server(ServerOptions options, pipeline::Engine& engine);
  ~Server();
  Server(const Server&) = delete;
  Server& operator=(const Server&) = delete;

  /// Binds and starts serving. kUnavailable when the address cannot be bound
  /// (in use, or not an address of this machine), kInvalidArgument when it is
  /// not an IP address.
  Status Start();
  /// Stops accepting, closes sessions, joins the threads; idempotent.
  void Stop();
  /// The bound port (useful when options.port was 0). 0 before Start().
  std::uint16_t port() const;

  struct State;

 private:
  std::unique_ptr<State> state_;
};

}  // namespace anchoring::server

#endif  // ANCHORING_SERVER_SERVER_H_
