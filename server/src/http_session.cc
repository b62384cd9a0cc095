#include "http_session.h"

#include <boost/asio/dispatch.hpp>
#include <boost/beast/websocket/rfc6455.hpp>

#include "anchoring/core/log.h"
#include "websocket_session.h"

namespace anchoring::server {

namespace beast = boost::beast;
namespace http = beast::http;
namespace net = boost::asio;

namespace {
constexpr std::uint32_t kHeaderLimit = 16 * 1024;

// 50, 0.5, 1e-06: the shortest form, for messages.
std::string Number(double value) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%g", value);
  return buf;
}
}  // namespace

std::string SharedState::NextRequestId() {
  // splitmix64 of (seed + counter): unique per request, unguessable enough for logs.
  std::uint64_t z = id_seed + 0x9E3779B97F4A7C15ull * (requests.fetch_add(1) + 1);
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
  z ^= z >> 31;
  char buf[9];
  std::snprintf(buf, sizeof buf, "%08x", static_cast<unsigned>(z & 0xffffffffu));
  return buf;
}

HttpSession::HttpSession(net::ip::tcp::socket&& socket, std::shared_ptr<SharedState> state)
    : stream_(std::move(socket)), state_(std::move(state)) {
  beast::error_code ec;
  const net::ip::address peer = stream_.socket().remote_endpoint(ec).address();
  client_ = ec ? "unknown" : peer.to_string();
  bool loopback = !ec && (peer.is_v4() ? peer.to_v4().is_loopback()
                                       : peer.to_v6().is_loopback() ||
                                             (peer.to_v6().is_v4_mapped() &&
                                              net::ip::make_address_v4(net::ip::v4_mapped, peer.to_v6()).is_loopback()));
  rate_limited_ = state_->rate_limiter && (!loopback || state_->options.rate_limit_loopback);
}

void HttpSession::Run() {
  net::dispatch(stream_.get_executor(), beast::bind_front_handler(&HttpSession::DoRead, shared_from_this()));
}

void HttpSession::DoRead() {
  parser_.emplace();
  parser_->header_limit(kHeaderLimit);
  parser_->body_limit(state_->options.body_limit);
  stream_.expires_after(std::chrono::seconds(state_->options.read_timeout_s));
  http::async_read_header(stream_, buffer_, *parser_,
                          beast::bind_front_handler(&HttpSession::OnReadHeader, shared_from_this()));
}

void HttpSession::OnReadHeader(beast::error_code ec, std::size_t bytes) {
  if (ec) return OnRead(ec, bytes);
  const auto& header = parser_->get();
  std::optional<ApiResponse> refused;
  if (rate_limited_) {
    if (const long retry_after = state_->rate_limiter->Take(client_, std::chrono::steady_clock::now())) {
      refused = Router::ErrorResponse(
          ResourceExhaustedError("too many requests from " + client_ + ": at most " +
                                 Number(state_->options.rate_limit) + " a second (burst " +
                                 Number(state_->options.rate_burst) + "); retry after " +
                                 std::to_string(retry_after) + " s")
              .WithDetail("retry_after_s", std::to_string(retry_after)),
          state_->NextRequestId());
      refused->headers.emplace_back("Retry-After", std::to_string(retry_after));
    }
  }
  const auto method = header.method_string();
  if (!refused && IsWriteMethod(std::string_view(method.data(), method.size()))) {
    const auto authorization = header[http::field::authorization];
    if (Status s = CheckBearer(std::string_view(authorization.data(), authorization.size()), state_->options.token);
        !s.ok())
      refused = Router::ErrorResponse(s, state_->NextRequestId());
  }
  if (refused) {
    // The body, if any, stays unread: answer, then drain it and close.
    const bool body_follows = !parser_->is_done();
    drain_after_reply_ = body_follows;
    LOG_DEBUG << refused->status << " for " << header.method_string() << " " << header.target() << " from " << client_;
    read_done_ = std::chrono::steady_clock::now();  // for the metrics' latency
    return Reply(*refused, header.version(), header.keep_alive() && !body_follows);
  }
  http::async_read(stream_, buffer_, *parser_, beast::bind_front_handler(&HttpSession::OnRead, shared_from_this()));
}

void HttpSession::OnRead(beast::error_code ec, std::size_t) {
  if (ec == http::error::end_of_stream || ec == beast::error::timeout || ec == net::error::operation_aborted ||
      ec == net::error::connection_reset || ec == net::error::eof)
    return DoClose();
  read_done_ = std::chrono::steady_clock::now();
  route_.clear();
  const std::string request_id = state_->NextRequestId();
  if (ec == http::error::body_limit) {
    drain_after_reply_ = true;
    return Reply(Router::ErrorResponse(ResourceExhaustedError("the request body is over the limit of " +
                                                              std::to_string(state_->options.body_limit) + " bytes")
                                           .WithDetail("field", "body")
                                           .WithDetail("limit", std::to_string(state_->options.body_limit)),
                                       request_id),
                 11, /*keep_alive=*/false);
  }
  if (ec == http::error::header_limit) {
    return Reply(Router::ErrorResponse(ResourceExhaustedError("the request headers are over the limit of " +
                                                              std::to_string(kHeaderLimit) + " bytes")
                                           .WithDetail("field", "headers")
                                           .WithDetail("limit", std::to_string(kHeaderLimit)),
                                       request_id),
                 11, false);
  }
  if (ec) {
    return Reply(Router::ErrorResponse(InvalidArgumentError("malformed HTTP request: " + ec.message()), request_id),
                 11, false);
  }
  http::request<http::string_body> request = parser_->release();
  ApiRequest api;
  api.method = std::string(request.method_string());
  api.request_id = request_id;
  api.body = std::move(request.body());
  if (const auto it = request.find(http::field::authorization); it != request.end())
    api.headers.emplace("authorization", std::string(it->value()));
  if (const auto it = request.find(http::field::content_type); it != request.end())
    api.headers.emplace("content-type", std::string(it->value()));
  Status parsed = ParseTarget(std::string_view(request.target().data(), request.target().size()), api.path, api.query);
  if (parsed.ok() && api.path == kStreamPath && beast::websocket::is_upgrade(request)) {
    // The stream: the socket moves to a WebSocketSession, this session ends.
    state_->metrics.RecordRequest(kStreamPath, 101,
                                  std::chrono::duration<double>(std::chrono::steady_clock::now() - read_done_).count());
    std::make_shared<WebSocketSession>(stream_.release_socket(), state_)->Run(std::move(request));
    return;
  }
  const ApiResponse response = parsed.ok() ? state_->router.Dispatch(std::move(api))
                                           : Router::ErrorResponse(parsed, request_id);
  LOG_DEBUG << request_id << " " << request.method_string() << " " << request.target() << " -> " << response.status;
  Reply(response, request.version(), request.keep_alive());
}

void HttpSession::Reply(const ApiResponse& api, unsigned version, bool keep_alive) {
  response_ = {};
  response_.version(version);
  response_.result(static_cast<http::status>(api.status));
  response_.set(http::field::server, "anchord/" + state_->options.version);
  response_.set(http::field::content_type, api.content_type);
  response_.set(http::field::cache_control, "no-store");
  for (const auto& [name, value] : api.headers) response_.set(name, value);
  response_.body() = api.body;
  response_.keep_alive(keep_alive);
  response_.prepare_payload();
  route_ = api.route;
  status_ = api.status;
  http::async_write(stream_, response_,
                    beast::bind_front_handler(&HttpSession::OnWrite, shared_from_this(), !keep_alive));
}

void HttpSession::OnWrite(bool close, beast::error_code ec, std::size_t) {
  state_->metrics.RecordRequest(route_, status_,
                                std::chrono::duration<double>(std::chrono::steady_clock::now() - read_done_).count());
  if (!ec && close && drain_after_reply_) return DoDrain();
  if (ec || close) return DoClose();
  DoRead();
}

void HttpSession::DoDrain() {
  constexpr std::size_t kDrainLimit = 64u << 20;
  if (drained_ == 0) {
    beast::error_code ignored;
    stream_.socket().shutdown(net::ip::tcp::socket::shutdown_send, ignored);
    // One deadline for the whole drain: a client that trickles its body
    // byte by byte cannot hold the connection open.
    stream_.expires_after(std::chrono::seconds(2));
  }
  if (drained_ > kDrainLimit) return;  // enough: let the socket close
  stream_.async_read_some(net::buffer(drain_buffer_),
                          beast::bind_front_handler(&HttpSession::OnDrain, shared_from_this()));
}

void HttpSession::OnDrain(beast::error_code ec, std::size_t bytes) {
  if (ec) return;  // EOF, timeout or reset: the session ends and closes the socket
  drained_ += bytes;
  DoDrain();
}

void HttpSession::DoClose() {
  beast::error_code ec;
  stream_.socket().shutdown(net::ip::tcp::socket::shutdown_send, ec);
}

}  // namespace anchoring::server
