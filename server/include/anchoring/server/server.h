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
#include <functional>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include "anchoring/core/status.h"
#include "anchoring/pipeline/engine.h"

namespace anchoring::server {

class Router;

/// Security (README.md, API, Security): writes (POST, PUT, PATCH, DELETE) need
/// `Authorization: Bearer <token>` when a token is set; reads stay open. A
/// non-loopback bind_address needs a token. Each client address not on
/// loopback (and loopback too with rate_limit_loopback) may make rate_burst
/// requests at once and rate_limit a second after that; beyond, 429.
struct ServerOptions {
  std::string bind_address = "127.0.0.1";  // loopback unless told otherwise
  std::uint16_t port = 8080;               // 0 picks a free port (tests)
  int threads = 1;
  std::size_t body_limit = 1 << 20;        // bytes; larger bodies get 413
  int read_timeout_s = 10;                 // headers and body must arrive within this, from the first byte
                                           // (or from the previous response on a kept-alive connection)
  std::string token;                       // empty: no token (then only a loopback bind is allowed)
  double rate_limit = 50;                  // requests per second per client address; 0 turns the limit off
  double rate_burst = 100;                 // requests at once per client address
  bool rate_limit_loopback = false;        // loopback clients (benchmarks, local tools) are not limited by default
  /// The WebSocket stream's bound per client, in messages (websocket_session.h:
  /// a slow client's queue is thinned first, and the client dropped only
  /// when the bound is still passed).
  std::size_t stream_queue_limit = 256;
  /// SO_SNDBUF of stream sockets in bytes; 0 keeps the kernel's (auto-tuned,
  /// up to megabytes). Tests make it small so that a stalled client's
  /// backlog reaches the queue at once.
  int stream_send_buffer = 0;
  std::string version = "0.0.0";
  /// The dashboard's folder (doc_root), served at / for GET requests that
  /// no API route matches (static_files.h); empty serves no files.
  std::string web_root;
};

/// The checks Server::Start makes before it binds, for callers that want to
/// fail before a long start-up (anchord serve): kInvalidArgument when the
/// bind_address is not an IP address (field "bind") or the token (field
/// "token") or rate options ("rate-limit", "rate-burst") are malformed;
/// kFailedPrecondition (field "token") when the address is not loopback and
/// no token is set.
Status CheckServerOptions(const ServerOptions& options);

class Server {
 public:
  /// `engine` outlives the server; reads use its const queries, writes its commands.
  /// `extra_routes`, when given, adds routes after the API's own (tests and
  /// embedders); they get the same transport rules (token, body checks, rate limit).
  Server(ServerOptions options, pipeline::Engine& engine, std::function<void(Router&)> extra_routes = {});
  ~Server();
  Server(const Server&) = delete;
  Server& operator=(const Server&) = delete;

  /// Binds and starts serving. kUnavailable when the address cannot be bound
  /// (in use, or not an address of this machine); CheckServerOptions' errors.
  Status Start();
  /// Stops accepting, closes sessions, joins the threads; idempotent.
  void Stop();
  /// The bound port (useful when options.port was 0). 0 before Start().
  std::uint16_t port() const;
  /// The route table, (method, pattern) in the order added; empty before Start().
  std::vector<std::pair<std::string, std::string>> routes() const;

  struct State;

 private:
  std::unique_ptr<State> state_;
};

}  // namespace anchoring::server

#endif  // ANCHORING_SERVER_SERVER_H_
