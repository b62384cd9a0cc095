#include "websocket_session.h"

#include <boost/asio/post.hpp>
#include <nlohmann/json.hpp>

#include "anchoring/core/log.h"
#include "json_codec.h"
#include "security.h"

namespace anchoring::server {

namespace beast = boost::beast;
namespace http = beast::http;
namespace net = boost::asio;
namespace websocket = beast::websocket;

namespace {

constexpr std::size_t kMaxListedItems = 1000;  // "types" and "anchors" entries in one client message
constexpr std::size_t kMaxFilteredAnchors = 4096;  // included plus excluded anchor ids, per client
constexpr auto kCloseGrace = std::chrono::seconds(2);

Status BadMessage(std::string message, std::string field) {
  return InvalidArgumentError(std::move(message)).WithDetail("field", std::move(field));
}

}  // namespace

WebSocketSession::WebSocketSession(net::ip::tcp::socket&& socket, std::shared_ptr<SharedState> state)
    : ws_(std::move(socket)), state_(std::move(state)), close_timer_(ws_.get_executor()) {
  types_ = DefaultStreamTypes();
}

WebSocketSession::~WebSocketSession() {
  if (!accepted_) return;
  --state_->metrics.stream_connected;
  if (state_->hub) state_->hub->Leave(this);
}

void WebSocketSession::Run(http::request<http::string_body> request) {
  websocket::stream_base::timeout timeout;
  timeout.handshake_timeout = std::chrono::seconds(10);
  timeout.idle_timeout = kStreamIdleTimeout;
  timeout.keep_alive_pings = true;
  ws_.set_option(timeout);
  ws_.read_message_max(kStreamMessageLimit);
  ws_.set_option(websocket::stream_base::decorator([version = state_->options.version](websocket::response_type& r) {
    r.set(http::field::server, "anchord/" + version);
  }));
  if (state_->options.stream_send_buffer > 0) {
    beast::error_code ignored;
    beast::get_lowest_layer(ws_).socket().set_option(
        net::socket_base::send_buffer_size(state_->options.stream_send_buffer), ignored);
  }
  beast::get_lowest_layer(ws_).expires_never();  // the websocket timeouts above take over
  ws_.async_accept(request, beast::bind_front_handler(&WebSocketSession::OnAccept, shared_from_this()));
}

void WebSocketSession::OnAccept(beast::error_code ec) {
  if (ec) {
    LOG_DEBUG << "stream: handshake failed: " << ec.message();
    return;
  }
  accepted_ = true;
  ++state_->metrics.stream_connected;
  ++state_->metrics.stream_accepted;
  ws_.text(true);
  StreamMessagePtr snapshot = state_->hub ? state_->hub->Join(shared_from_this()) : nullptr;
  if (!snapshot) {  // the server is stopping
    closing_ = true;
    ws_.async_close(websocket::close_reason(websocket::close_code::going_away, "the server is stopping"),
                    [self = shared_from_this()](beast::error_code) {});
    return;
  }
  Enqueue(std::move(snapshot));
  DoRead();
}

void WebSocketSession::Send(StreamBatch batch) {
  net::post(ws_.get_executor(), [self = shared_from_this(), batch = std::move(batch)] {
    for (const StreamMessagePtr& m : *batch)
      if (self->Wanted(*m)) self->Enqueue(m);
  });
}

void WebSocketSession::Close() {
  net::post(ws_.get_executor(), [self = shared_from_this()] {
    if (self->closing_ || !self->accepted_) return;
    self->closing_ = true;
    self->ws_.async_close(websocket::close_reason(websocket::close_code::going_away, "the server is stopping"),
                          [self](beast::error_code) { self->close_timer_.cancel(); });
    self->close_timer_.expires_after(kCloseGrace);
    self->close_timer_.async_wait([self](beast::error_code ec) {
      if (!ec) beast::get_lowest_layer(self->ws_).close();
    });
  });
}

void WebSocketSession::DoRead() {
  ws_.async_read(buffer_, beast::bind_front_handler(&WebSocketSession::OnRead, shared_from_this()));
}

void WebSocketSession::OnRead(beast::error_code ec, std::size_t) {
  if (ec) close_timer_.cancel();  // the session ends now; its close timer must not keep it for kCloseGrace
  if (ec == beast::error::timeout) {
    ++state_->metrics.stream_dropped;
    LOG_WARNING << "stream: closed a client silent for " << kStreamIdleTimeout.count() << " s";
    return;
  }
  if (ec == websocket::error::message_too_big) {
    // Beast fails the connection for a message over read_message_max; tell
    // the client why first, in the one shape, as far as it can be sent.
    LOG_DEBUG << "stream: client message over " << kStreamMessageLimit << " bytes";
    return;
  }
  if (ec) return;  // closed by the client, or the socket ended: the session ends
  if (!ws_.got_text()) {
    buffer_.consume(buffer_.size());
    EnqueueText("error", StreamErrorText(BadMessage("the stream takes JSON text messages, not binary ones", "/"),
                                         state_->NextRequestId()));
    return DoRead();
  }
  const std::string text = beast::buffers_to_string(buffer_.data());
  buffer_.consume(buffer_.size());
  HandleClientMessage(text);
  DoRead();
}

void WebSocketSession::HandleClientMessage(const std::string& text) {
  const auto fail = [this](const Status& status) {
    EnqueueText("error", StreamErrorText(status, state_->NextRequestId()));
  };
  const nlohmann::json message = nlohmann::json::parse(text, nullptr, /*allow_exceptions=*/false);
  if (message.is_discarded()) return fail(BadMessage("the message is not valid JSON", "/"));
  // Strict, as for HTTP bodies: no duplicate keys, nesting at most
  // kMaxJsonDepth (nothing deeper goes near a recursive function).
  if (!CheckJsonBody("application/json", text).ok())
    return fail(BadMessage("the message is not strict JSON (a key given twice, or nesting deeper than " +
                               std::to_string(kMaxJsonDepth) + ")", "/"));
  if (!message.is_object()) return fail(BadMessage("the message must be a JSON object", "/"));
  for (const auto& [key, value] : message.items())
    if (key != "type" && key != "types" && key != "anchors")
      return fail(BadMessage("unknown field '" + key + "'", "/" + key));
  const auto type = message.find("type");
  if (type == message.end() || !type->is_string())
    return fail(BadMessage("'type' must be \"subscribe\" or \"unsubscribe\"", "/type"));
  const bool subscribe = *type == "subscribe";
  if (!subscribe && *type != "unsubscribe")
    return fail(BadMessage("type '" + type->get<std::string>() + "' is not \"subscribe\" or \"unsubscribe\"", "/type"));

  std::optional<std::bitset<kStreamTypes.size()>> types;
  if (const auto list = message.find("types"); list != message.end()) {
    if (!list->is_array() || list->size() > kMaxListedItems)
      return fail(BadMessage("'types' must be an array of message types", "/types"));
    types.emplace();
    for (std::size_t i = 0; i < list->size(); ++i) {
      const nlohmann::json& t = (*list)[i];
      const std::optional<std::size_t> index = t.is_string() ? StreamTypeIndex(t.get<std::string>()) : std::nullopt;
      if (!index) {
        std::string names;
        for (const char* name : kStreamTypes) names += (names.empty() ? "" : ", ") + std::string(name);
        return fail(BadMessage((t.is_string() ? "'" + t.get<std::string>() + "'" : std::string("a ") + t.type_name()) +
                                   " is not a message type; use " + names,
                               "/types/" + std::to_string(i)));
      }
      types->set(*index);
    }
  }
  std::optional<std::set<std::string>> ids;
  if (const auto list = message.find("anchors"); list != message.end()) {
    if (!list->is_array() || list->size() > kMaxListedItems)
      return fail(BadMessage("'anchors' must be an array of anchor ids", "/anchors"));
    ids.emplace();
    for (std::size_t i = 0; i < list->size(); ++i) {
      const nlohmann::json& a = (*list)[i];
      Result<AnchorId> id = a.is_string() ? ParseAnchorId(a.get<std::string>())
                                          : Result<AnchorId>(InvalidArgumentError(std::string("a ") + a.type_name() + " is not an anchor id"));
      if (!id.ok()) return fail(BadMessage(id.status().message(), "/anchors/" + std::to_string(i)));
      ids->insert(id->value());
    }
  }
  if (subscribe) {
    if (!types && !ids) {  // {"type": "subscribe"}: everything again (the default types)
      types_ = DefaultStreamTypes();
      all_anchors_ = true;
      included_.clear();
      excluded_.clear();
    }
    // From the default (or every type), a subscribe that names a default type
    // keeps only those listed; afterwards, or naming opt-in types only
    // (camera), it adds them: {"types": ["camera"]} never drops the anchors.
    if (types) {
      const bool narrows = (*types & DefaultStreamTypes()).any() && (types_ == DefaultStreamTypes() || types_.all());
      types_ = narrows ? *types : (types_ | *types);
    }
    if (ids) {
      if (all_anchors_ && excluded_.empty()) {
        all_anchors_ = false;
        included_ = *ids;
      } else if (all_anchors_) {
        for (const std::string& id : *ids) excluded_.erase(id);
      } else {
        included_.insert(ids->begin(), ids->end());
      }
    }
  } else {
    if (!types && !ids) return fail(BadMessage("unsubscribe needs 'types' or 'anchors'", "/types"));
    if (types) types_ &= ~*types;
    if (ids) {
      if (all_anchors_) {
        excluded_.insert(ids->begin(), ids->end());
      } else {
        for (const std::string& id : *ids) included_.erase(id);
      }
    }
  }
  wants_camera_ = types_.test(*StreamTypeIndex("camera"));
  // Bounded: the filters live as long as the connection.
  if (included_.size() + excluded_.size() > kMaxFilteredAnchors) {
    included_.clear();
    excluded_.clear();
    all_anchors_ = true;
    return fail(BadMessage("more than " + std::to_string(kMaxFilteredAnchors) +
                               " anchors in the filters; they are reset to every anchor",
                           "/anchors"));
  }
  EnqueueText("subscribed", SubscriptionText());
}

std::string WebSocketSession::SubscriptionText() const {
  nlohmann::json types = nlohmann::json::array();
  for (std::size_t i = 0; i < kStreamTypes.size(); ++i)
    if (types_.test(i)) types.push_back(kStreamTypes[i]);
  const nlohmann::json anchors = all_anchors_ ? nlohmann::json() : nlohmann::json(included_);
  return "{\"type\":\"subscribed\",\"types\":" + types.dump() + ",\"anchors\":" + anchors.dump() +
         ",\"excluded_anchors\":" + nlohmann::json(excluded_).dump() + "}";
}

bool WebSocketSession::Wanted(const StreamMessage& m) const {
  if (const std::optional<std::size_t> index = StreamTypeIndex(m.type); index && !types_.test(*index)) return false;
  if (m.anchor_ids.empty()) return true;
  for (const std::string& id : m.anchor_ids)
    if (all_anchors_ ? excluded_.count(id) == 0 : included_.count(id) > 0) return true;
  return false;
}

void WebSocketSession::EnqueueText(std::string type, std::string text) {
  auto m = std::make_shared<StreamMessage>();
  m->type = std::move(type);
  m->text = std::move(text);
  Enqueue(std::move(m));
}

void WebSocketSession::Enqueue(StreamMessagePtr message) {
  if (closing_) return;
  const std::size_t limit = state_->options.stream_queue_limit;
  if (queue_.size() >= limit) {
    // Thin: keep the newest of each (type, coalesce_key), newest first; the
    // front is being written and stays.
    std::set<std::pair<std::string, std::string>> newer;
    if (!message->coalesce_key.empty()) newer.emplace(message->type, message->coalesce_key);
    std::deque<StreamMessagePtr> kept;
    std::uint64_t thinned = 0;
    for (std::size_t i = queue_.size(); i-- > 0;) {
      const StreamMessagePtr& m = queue_[i];
      if (i > 0 || !writing_) {
        if (!m->coalesce_key.empty() && !newer.emplace(m->type, m->coalesce_key).second) {
          ++thinned;
          continue;
        }
      }
      kept.push_front(m);
    }
    queue_ = std::move(kept);
    state_->metrics.stream_thinned += thinned;
    if (queue_.size() >= limit)
      return Drop("too slow: " + std::to_string(queue_.size()) + " messages behind");
  }
  queue_.push_back(std::move(message));
  if (!writing_) DoWrite();
}

void WebSocketSession::DoWrite() {
  writing_ = true;
  ws_.async_write(net::buffer(queue_.front()->text),
                  beast::bind_front_handler(&WebSocketSession::OnWrite, shared_from_this()));
}

void WebSocketSession::OnWrite(beast::error_code ec, std::size_t) {
  writing_ = false;
  if (ec) {  // the socket ended; the pending read ends the session, and nothing more is written
    closing_ = true;
    return;
  }
  ++state_->metrics.stream_messages;
  queue_.pop_front();
  if (!queue_.empty() && !closing_) DoWrite();
}

void WebSocketSession::Drop(const std::string& reason) {
  closing_ = true;
  ++state_->metrics.stream_dropped;
  LOG_WARNING << "stream: dropped a client, " << reason;
  ws_.async_close(websocket::close_reason(websocket::close_code::policy_error, reason),
                  [self = shared_from_this()](beast::error_code) { self->close_timer_.cancel(); });
  // A client that reads nothing never takes the close frame either.
  close_timer_.expires_after(kCloseGrace);
  close_timer_.async_wait([self = shared_from_this()](beast::error_code ec) {
    if (!ec) beast::get_lowest_layer(self->ws_).close();
  });
}

}  // namespace anchoring::server
