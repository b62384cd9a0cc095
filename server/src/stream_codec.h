// The WebSocket stream's messages (README.md, API: the stream): the stream's
// half of json_codec, built on its AnchorJson and RecognizedActionJson so
// that an anchor reads the same over REST and over the stream.
//
// Every message is a JSON object whose first member is "type". Anchor
// messages: {"type": "anchor.tracked", "frame": N, "t": stamp, "anchor_id",
// "details": {...}, "anchor": {the REST anchor}}. The text is built once per
// message and shared by every client. Pure functions; thread-safe.
#ifndef ANCHORING_SERVER_SRC_STREAM_CODEC_H_
#define ANCHORING_SERVER_SRC_STREAM_CODEC_H_

#include <array>
#include <bitset>
#include <memory>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "anchoring/pipeline/engine.h"

namespace anchoring::server {

/// The types a client can subscribe to, in this order.
inline constexpr std::array<const char*, 10> kStreamTypes = {
    "anchor.acquired", "anchor.reacquired", "anchor.tracked",   "anchor.lost", "anchor.deleted",
    "anchor.merged",   "anchor.relabelled", "action.predicted", "stats",       "camera"};
using StreamTypeSet = std::bitset<kStreamTypes.size()>;
/// The types a client gets until it subscribes: every type but "camera"
/// (a JPEG image, tens of KB, up to kCameraMessageRate a second), which a
/// client asks for by name.
StreamTypeSet DefaultStreamTypes();
inline constexpr double kCameraMessageRate = 10.0;  // camera messages per second, at most
/// The index of a type in kStreamTypes; nullopt for any other text.
std::optional<std::size_t> StreamTypeIndex(const std::string& type);

/// One message to send, shared by every client it goes to.
struct StreamMessage {
  std::string type;
  /// The anchors it is about, for the anchor filter: one for anchor.*, the
  /// pair for action.predicted, none for the others (never filtered by anchor).
  std::vector<std::string> anchor_ids;
  /// Not empty: a newer message with the same type and key makes this one
  /// redundant, so a slow client's queue may drop it (tracking, continuous
  /// re-acquires, a live action's update, stats).
  std::string coalesce_key;
  std::string text;
};
using StreamMessagePtr = std::shared_ptr<const StreamMessage>;

/// The stream type of an anchor event; nullopt for kAction (recognition is
/// streamed as action.predicted).
std::optional<std::string> StreamTypeOf(anchors::EventKind kind);

/// One frame's messages: its anchor events in order, then an
/// action.predicted per live action when the recognition changed
/// (`previous_actions` is the last frame's snapshot).
std::vector<StreamMessagePtr> FrameMessages(const pipeline::EngineEvent& event,
                                            const pipeline::ActionsSnapshot* previous_actions);

/// {"type": "snapshot", "frame", "t", "anchors": [every anchor], "actions": [the live ones]}
StreamMessagePtr SnapshotMessage(std::uint64_t frame, const anchors::AnchorSet& anchors,
                                 const pipeline::ActionsSnapshot& actions);

/// {"type": "camera", "frame", "t", "width", "height", "jpeg": base64 of `jpeg`,
///  "boxes": [{"anchor_id", "category", "x", "y", "width", "height"}]} (image pixels)
StreamMessagePtr CameraMessage(const pipeline::CameraView& view, const std::string& jpeg);
/// Standard base64 (RFC 4648, with padding).
std::string Base64(const std::string& bytes);

/// {"type": "stats", "t", "frames_received", "frame_rate", "perception_ms", "anchoring_ms",
///  "anchors", "live_actions", "clients", "source_state", "source_error" (when failed),
///  "last_frame_age_s" (null before the first frame), "table" ([a, b, c, d] or null)}
StreamMessagePtr StatsMessage(const pipeline::EngineStatus& status, std::size_t clients, Time now);

/// {"type": "error", "error": {the one error shape}}
std::string StreamErrorText(const Status& status, const std::string& request_id);

}  // namespace anchoring::server

#endif  // ANCHORING_SERVER_SRC_STREAM_CODEC_H_
