// One HTTP connection: read a request's header (size limit, read timeout);
// take a token from its client's rate-limit bucket and check a write's bearer
// token before reading its body, so a client over its limit or without the
// token cannot make the daemon read a body; read the body (size limit, the
// same timeout); route it; write the response; keep the connection alive if
// asked. (The router checks the token again: the rule is its, for every route.)
// Lives in shared_ptrs held by its pending async operations (Beast style).
#ifndef ANCHORING_SERVER_SRC_HTTP_SESSION_H_
#define ANCHORING_SERVER_SRC_HTTP_SESSION_H_

#include <boost/asio/ip/tcp.hpp>
#include <boost/beast/core.hpp>
#include <boost/beast/http.hpp>
#include <array>
#include <memory>
#include <optional>

#include "shared_state.h"

namespace anchoring::server {

class HttpSession : public std::enable_shared_from_this<HttpSession> {
 public:
  HttpSession(boost::asio::ip::tcp::socket&& socket, std::shared_ptr<SharedState> state);
  void Run();

 private:
  void DoRead();
  void OnReadHeader(boost::beast::error_code ec, std::size_t bytes);
  void OnRead(boost::beast::error_code ec, std::size_t bytes);
  void Reply(const ApiResponse& api, unsigned version, bool keep_alive);
  void OnWrite(bool close, boost::beast::error_code ec, std::size_t bytes);
  void DoClose();
  // Lingering close: after answering a request we did not read to its end
  // (a body over the limit), read and discard what the client still sends,
  // for a while, so that it can finish writing and read our answer instead of
  // getting a reset.
  void DoDrain();
  void OnDrain(boost::beast::error_code ec, std::size_t bytes);

  boost::beast::tcp_stream stream_;
  boost::beast::flat_buffer buffer_;
  std::shared_ptr<SharedState> state_;
  std::string client_;          // the peer's address: the rate limit's key
  bool rate_limited_ = false;   // whether this client is subject to the rate limit
  std::optional<boost::beast::http::request_parser<boost::beast::http::string_body>> parser_;
  boost::beast::http::response<boost::beast::http::string_body> response_;
  // For the metrics: the answered request's route and status, and when its read ended.
  std::string route_;
  int status_ = 0;
  std::chrono::steady_clock::time_point read_done_;
  bool drain_after_reply_ = false;
  std::size_t drained_ = 0;
  std::array<char, 16384> drain_buffer_;
};

}  // namespace anchoring::server

#endif  // ANCHORING_SERVER_SRC_HTTP_SESSION_H_
