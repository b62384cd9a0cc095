#include "stream_codec.h"

#include <cmath>

#include "errors.h"
#include "json_codec.h"

namespace anchoring::server {

namespace {

double Round(double value, double scale) { return std::round(value * scale) / scale; }

std::string Quoted(const std::string& text) { return nlohmann::json(text).dump(); }

// The first members in a fixed order ("type" first), then the rest.
std::string Envelope(const std::string& type, std::uint64_t frame, Time t, const std::string& rest) {
  std::string out = "{\"type\":" + Quoted(type) + ",\"frame\":" + std::to_string(frame) +
                    ",\"t\":" + nlohmann::json(ToSeconds(t)).dump();
  if (!rest.empty()) out += "," + rest;
  out += "}";
  return out;
}

}  // namespace

StreamTypeSet DefaultStreamTypes() {
  StreamTypeSet types;
  types.set();
  types.reset(*StreamTypeIndex("camera"));
  return types;
}

std::optional<std::size_t> StreamTypeIndex(const std::string& type) {
  for (std::size_t i = 0; i < kStreamTypes.size(); ++i)
    if (type == kStreamTypes[i]) return i;
  return std::nullopt;
}

std::optional<std::string> StreamTypeOf(anchors::EventKind kind) {
  switch (kind) {
    case anchors::EventKind::kAcquire: return "anchor.acquired";
    case anchors::EventKind::kReacquire: return "anchor.reacquired";
    case anchors::EventKind::kTrack: return "anchor.tracked";
    case anchors::EventKind::kLost: return "anchor.lost";
    case anchors::EventKind::kDelete: return "anchor.deleted";
    case anchors::EventKind::kMerge: return "anchor.merged";
    case anchors::EventKind::kRelabel: return "anchor.relabelled";
    case anchors::EventKind::kAction: return std::nullopt;
  }
  return std::nullopt;
}

std::vector<StreamMessagePtr> FrameMessages(const pipeline::EngineEvent& event,
                                            const pipeline::ActionsSnapshot* previous_actions) {
  std::vector<StreamMessagePtr> out;
  out.reserve(event.events.size() + 2);
  for (const anchors::AnchorEvent& e : event.events) {
    const std::optional<std::string> type = StreamTypeOf(e.kind);
    if (!type) continue;
    history::AnchorRecord record;
    bool found = false;
    if (event.anchors) {
      if (const anchors::Anchor* a = event.anchors->Find(e.anchor_id)) {
        record.anchor = *a;
        record.state = anchors::AnchorStateName(a->state);
        found = true;
      }
    }
    if (!found) {
      // Removed this frame (deleted, merged away): as it was, marked deleted.
      for (const anchors::Anchor& a : event.removed)
        if (a.anchor_id == e.anchor_id) {
          record.anchor = a;
          found = true;
        }
      record.state = "deleted";
      record.deleted_at = event.stamp;
    }
    nlohmann::json details = nlohmann::json::object();
    for (const auto& [k, v] : e.details) details[k] = v;
    std::string rest = "\"anchor_id\":" + Quoted(e.anchor_id.value()) + ",\"details\":" + details.dump() +
                       ",\"anchor\":" + (found ? AnchorJson(record).dump() : std::string("null"));
    auto m = std::make_shared<StreamMessage>();
    m->type = *type;
    m->anchor_ids = {e.anchor_id.value()};
    if (e.kind == anchors::EventKind::kTrack || (e.kind == anchors::EventKind::kReacquire && e.continuous))
      m->coalesce_key = e.anchor_id.value();
    m->text = Envelope(*type, event.frame, e.stamp, rest);
    out.push_back(std::move(m));
  }
  // The live recognition, when it changed (a new snapshot: the engine makes
  // one only while something is live or has just ended).
  if (event.actions && event.actions.get() != previous_actions) {
    for (const pipeline::RecognizedAction& r : event.actions->live) {
      auto m = std::make_shared<StreamMessage>();
      m->type = "action.predicted";
      m->anchor_ids = {r.a.value(), r.b.value()};
      m->coalesce_key = std::to_string(r.action_id);
      m->text = Envelope(m->type, event.frame, event.stamp, "\"action\":" + RecognizedActionJson(r).dump());
      out.push_back(std::move(m));
    }
  }
  return out;
}

StreamMessagePtr SnapshotMessage(std::uint64_t frame, const anchors::AnchorSet& set,
                                 const pipeline::ActionsSnapshot& actions) {
  nlohmann::json list = nlohmann::json::array();
  for (const anchors::Anchor& a : set.anchors) {
    history::AnchorRecord r;
    r.anchor = a;
    r.state = anchors::AnchorStateName(a.state);
    list.push_back(AnchorJson(r));
  }
  nlohmann::json live = nlohmann::json::array();
  for (const pipeline::RecognizedAction& r : actions.live) live.push_back(RecognizedActionJson(r));
  auto m = std::make_shared<StreamMessage>();
  m->type = "snapshot";
  m->text = Envelope(m->type, frame, set.stamp, "\"anchors\":" + list.dump() + ",\"actions\":" + live.dump());
  return m;
}

std::string Base64(const std::string& bytes) {
  static constexpr char kAlphabet[] = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
  std::string out;
  out.reserve((bytes.size() + 2) / 3 * 4);
  std::size_t i = 0;
  for (; i + 2 < bytes.size(); i += 3) {
    const unsigned v = (static_cast<unsigned char>(bytes[i]) << 16) | (static_cast<unsigned char>(bytes[i + 1]) << 8) |
                       static_cast<unsigned char>(bytes[i + 2]);
    out += {kAlphabet[v >> 18], kAlphabet[(v >> 12) & 63], kAlphabet[(v >> 6) & 63], kAlphabet[v & 63]};
  }
  if (i + 1 == bytes.size()) {
    const unsigned v = static_cast<unsigned char>(bytes[i]) << 16;
    out += {kAlphabet[v >> 18], kAlphabet[(v >> 12) & 63], '=', '='};
  } else if (i + 2 == bytes.size()) {
    const unsigned v = (static_cast<unsigned char>(bytes[i]) << 16) | (static_cast<unsigned char>(bytes[i + 1]) << 8);
    out += {kAlphabet[v >> 18], kAlphabet[(v >> 12) & 63], kAlphabet[(v >> 6) & 63], '='};
  }
  return out;
}

StreamMessagePtr CameraMessage(const pipeline::CameraView& view, const std::string& jpeg) {
  nlohmann::json boxes = nlohmann::json::array();
  for (const pipeline::CameraView::Box& b : view.boxes)
    boxes.push_back({{"anchor_id", b.anchor_id.value()},
                     {"category", b.category},
                     {"x", b.box.x},
                     {"y", b.box.y},
                     {"width", b.box.width},
                     {"height", b.box.height}});
  auto m = std::make_shared<StreamMessage>();
  m->type = "camera";
  m->coalesce_key = "camera";
  m->text = Envelope(m->type, view.frame, view.stamp,
                     "\"width\":" + std::to_string(view.width) + ",\"height\":" + std::to_string(view.height) +
                         ",\"boxes\":" + boxes.dump() + ",\"jpeg\":\"" + Base64(jpeg) + "\"");
  return m;
}

StreamMessagePtr StatsMessage(const pipeline::EngineStatus& s, std::size_t clients, Time now) {
  nlohmann::json body = {{"frames_received", s.frames_received},  {"frame_rate", Round(s.frame_rate, 100)},
                         {"perception_ms", Round(s.perception_ms, 100)},
                         {"anchoring_ms", Round(s.anchoring_ms, 1000)}, {"anchors", s.anchors},
                         {"live_actions", s.live_actions},         {"clients", clients},
                         {"source_state", pipeline::SourceStateName(s.source_state)}};
  if (s.source_state == pipeline::SourceState::kFailed) body["source_error"] = s.source_error;
  body["last_frame_age_s"] = s.last_frame_age_s ? nlohmann::json(Round(*s.last_frame_age_s, 1000)) : nlohmann::json();
  body["table"] = s.table_plane ? nlohmann::json({Round(s.table_plane->x(), 1e5), Round(s.table_plane->y(), 1e5),
                                                  Round(s.table_plane->z(), 1e5), Round(s.table_plane->w(), 1e5)})
                                : nlohmann::json();
  std::string rest = body.dump();
  rest = rest.substr(1, rest.size() - 2);  // the members, without the braces
  auto m = std::make_shared<StreamMessage>();
  m->type = "stats";
  m->coalesce_key = "stats";
  m->text = Envelope(m->type, s.frames_received, now, rest);
  return m;
}

std::string StreamErrorText(const Status& status, const std::string& request_id) {
  return "{\"type\":\"error\",\"error\":" + ErrorJson(status, request_id)["error"].dump() + "}";
}

}  // namespace anchoring::server
