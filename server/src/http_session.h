// One HTTP connection: read a request (header and body limits, read timeout),
// route it, write the response, and keep the connection alive if asked.
// Lives in shared_ptrs held by its pending async operations (Beast style).
#ifndef ANCHORING_SERVER_SRC_HTTP_SESSION_H_
#define ANCHORING_SERVER_SRC_HTTP_SESSION_H_

#include <boost/asio/ip/tcp.hpp>
#include <boost/beast/core.hpp>
#include <boost/beast/http.hpp>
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
  void OnRead(boost::beast::error_code ec, std::size_t bytes);
  void Reply(const ApiResponse& api, unsigned version, bool keep_alive);
  void OnWrite(bool close, boost::beast::error_code ec, std::size_t bytes);
  void DoClose();

  boost::beast::tcp_stream stream_;
  boost::beast::flat_buffer buffer_;
  std::shared_ptr<SharedState> state_;
  std::optional<boost::beast::http::request_parser<boost::beast::http::string_body>> parser_;
  boost::beast::http::response<boost::beast::http::string_body> response_;
};

}  // namespace anchoring::server

#endif  // ANCHORING_SERVER_SRC_HTTP_SESSION_H_
