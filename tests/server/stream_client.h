// A blocking Beast WebSocket client of /api/v1/stream for the stream and
// dashboard tests.
#ifndef ANCHORING_TESTS_SERVER_STREAM_CLIENT_H_
#define ANCHORING_TESTS_SERVER_STREAM_CLIENT_H_

#include <gtest/gtest.h>
#include <sys/socket.h>
#include <sys/time.h>

#include <boost/asio/ip/tcp.hpp>
#include <boost/beast/core.hpp>
#include <boost/beast/websocket.hpp>
#include <nlohmann/json.hpp>
#include <string>

namespace anchoring::server {

// A blocking WebSocket client; every read gives up after 5 s (SO_RCVTIMEO),
// so a missing message fails the test instead of hanging it.
class StreamClient {
 public:
  explicit StreamClient(std::uint16_t port, int receive_buffer = 0) : ws_(ioc_) {
    boost::asio::ip::tcp::socket& socket = ws_.next_layer();
    socket.open(boost::asio::ip::tcp::v4());
    if (receive_buffer > 0) socket.set_option(boost::asio::socket_base::receive_buffer_size(receive_buffer));
    timeval tv{5, 0};
    ::setsockopt(socket.native_handle(), SOL_SOCKET, SO_RCVTIMEO, &tv, sizeof tv);
    socket.connect({boost::asio::ip::make_address("127.0.0.1"), port});
    ws_.handshake("127.0.0.1", "/api/v1/stream");
  }
  nlohmann::json Read() {
    boost::beast::flat_buffer buffer;
    boost::beast::error_code ec;
    ws_.read(buffer, ec);
    if (ec) {
      ADD_FAILURE() << "read: " << ec.message();
      return nlohmann::json();
    }
    return nlohmann::json::parse(boost::beast::buffers_to_string(buffer.data()));
  }
  // The next message whose type is not "stats" (sent once a second, whenever);
  // null, and a failure, after 5 stats in a row.
  nlohmann::json ReadEvent() {
    for (int stats = 0; stats < 5; ++stats) {
      nlohmann::json m = Read();
      if (m.is_null() || m["type"] != "stats") return m;
    }
    ADD_FAILURE() << "only stats for 5 s";
    return nlohmann::json();
  }
  void Write(const std::string& text, bool binary = false) {
    ws_.binary(binary);
    ws_.write(boost::asio::buffer(text));
  }
  // The error a bad message gets, without its request id.
  nlohmann::json ErrorFor(const std::string& text, bool binary = false) {
    Write(text, binary);
    nlohmann::json m = ReadEvent();
    if (m.contains("error")) m["error"].erase("request_id");
    return m;
  }

 private:
  boost::asio::io_context ioc_;
  boost::beast::websocket::stream<boost::asio::ip::tcp::socket> ws_;
};

}  // namespace anchoring::server

#endif  // ANCHORING_TESTS_SERVER_STREAM_CLIENT_H_
