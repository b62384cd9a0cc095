#include "anchoring/client/client.h"

#include <boost/asio/connect.hpp>
#include <boost/asio/ip/tcp.hpp>
#include <boost/beast/core.hpp>
#include <boost/beast/http.hpp>
#include <cctype>

namespace anchoring::client {

namespace beast = boost::beast;
namespace http = beast::http;
namespace net = boost::asio;

nlohmann::json Response::json() const { return nlohmann::json::parse(body, nullptr, /*allow_exceptions=*/false); }

Client::Client(std::string host, std::uint16_t port, std::string token)
    : host_(std::move(host)), port_(port), token_(std::move(token)) {}

Result<Response> Client::Request(const std::string& method, const std::string& target, const std::string& body,
                                 const std::map<std::string, std::string>& headers) {
  net::io_context ioc;
  net::ip::tcp::resolver resolver(ioc);
  beast::tcp_stream stream(ioc);
  beast::error_code ec;
  const auto endpoints = resolver.resolve(host_, std::to_string(port_), ec);
  if (ec) return UnavailableError("cannot resolve " + host_ + ": " + ec.message());
  stream.expires_after(std::chrono::milliseconds(timeout_ms_));
  stream.connect(endpoints, ec);
  if (ec) return UnavailableError("cannot connect to " + host_ + ":" + std::to_string(port_) + ": " + ec.message());

  http::request<http::string_body> request(http::string_to_verb(method), target, 11);
  if (request.method() == http::verb::unknown) request.method_string(method);
  request.set(http::field::host, host_);
  request.set(http::field::user_agent, "anchord-client");
  if (!token_.empty()) request.set(http::field::authorization, "Bearer " + token_);
  for (const auto& [name, value] : headers) request.set(name, value);
  request.body() = body;
  request.prepare_payload();
  http::write(stream, request, ec);
  if (ec) return UnavailableError("cannot send the request: " + ec.message());

  beast::flat_buffer buffer;
  http::response_parser<http::string_body> parser;
  parser.body_limit(64u << 20);
  http::read(stream, buffer, parser, ec);
  if (ec == beast::error::timeout) return DeadlineExceededError("no response within " + std::to_string(timeout_ms_) + " ms");
  if (ec) return UnavailableError("cannot read the response: " + ec.message());
  const auto& message = parser.get();
  Response response;
  response.status = static_cast<int>(message.result_int());
  for (const auto& field : message) {
    std::string name(field.name_string());
    for (char& c : name) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
    response.headers[name] = std::string(field.value());
  }
  response.body = message.body();
  stream.socket().shutdown(net::ip::tcp::socket::shutdown_both, ec);
  return response;
}

}  // namespace anchoring::client
