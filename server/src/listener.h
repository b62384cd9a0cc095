// Accepts connections and starts an HttpSession for each (Beast chat-multi).
#ifndef ANCHORING_SERVER_SRC_LISTENER_H_
#define ANCHORING_SERVER_SRC_LISTENER_H_

#include <boost/asio/io_context.hpp>
#include <boost/asio/ip/tcp.hpp>
#include <boost/beast/core/error.hpp>
#include <memory>

#include "anchoring/core/status.h"
#include "shared_state.h"

namespace anchoring::server {

class Listener : public std::enable_shared_from_this<Listener> {
 public:
  Listener(boost::asio::io_context& ioc, std::shared_ptr<SharedState> state);
  /// Opens, binds and listens; kUnavailable with the reason when it cannot.
  Status Bind(const boost::asio::ip::tcp::endpoint& endpoint);
  void Run() { DoAccept(); }
  void Close();
  std::uint16_t port() const;

 private:
  void DoAccept();
  void OnAccept(boost::beast::error_code ec, boost::asio::ip::tcp::socket socket);

  boost::asio::io_context& ioc_;
  boost::asio::ip::tcp::acceptor acceptor_;
  std::shared_ptr<SharedState> state_;
};

}  // namespace anchoring::server

#endif  // ANCHORING_SERVER_SRC_LISTENER_H_
