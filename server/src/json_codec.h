// The only place JSON meets engine types (to JSON, and request checks).
// Field names are the glossary's, spelled as in SQL and C++ (README.md).
#ifndef ANCHORING_SERVER_SRC_JSON_CODEC_H_
#define ANCHORING_SERVER_SRC_JSON_CODEC_H_

#include <initializer_list>
#include <optional>
#include <nlohmann/json.hpp>
#include <string>

#include "anchoring/pipeline/engine.h"
#include "anchoring/pipeline/planner.h"
#include "router.h"

namespace anchoring::server {

/// The /health body.
nlohmann::json HealthJson(const pipeline::EngineStatus& status, const std::string& version, Time now);

/// kInvalidArgument naming the first query parameter not in `allowed`.
Status RejectQuery(const ApiRequest& request, std::initializer_list<const char*> allowed);

/// The query parameter's value, when given.
std::optional<std::string> OptionalQuery(const ApiRequest& request, const char* name);
/// A time parameter (seconds since the epoch or ISO 8601 UTC), when given;
/// kInvalidArgument naming the field when malformed.
Result<std::optional<Time>> TimeQuery(const ApiRequest& request, const char* name);

struct TimeWindow {
  Time from{};
  Time to = Time::max();
};
/// ?from=&to= (both optional); kInvalidArgument when malformed or from > to.
Result<TimeWindow> WindowQuery(const ApiRequest& request);
/// ?limit= in [1, max], default `fallback`; kInvalidArgument naming "limit" otherwise.
Result<std::size_t> LimitQuery(const ApiRequest& request, std::size_t fallback, std::size_t max);
/// A syntactically valid anchor id: 1 to 128 of [a-z0-9-_.]. kInvalidArgument naming "anchor_id".
Result<AnchorId> ParseAnchorId(const std::string& text);

/// A POST body parsed strictly, for every POST route: one JSON object (no
/// trailing bytes, valid UTF-8) whose members are all in `allowed`, none
/// twice. kInvalidArgument with details field "body" (and "offset", the
/// byte where parsing stopped) for malformed JSON or a non-object, and
/// field "<member>" for an unknown or repeated member.
Result<nlohmann::json> ParseJsonObject(const std::string& body, std::initializer_list<const char*> allowed);
/// A required string member; kInvalidArgument naming it when missing or not a string.
Result<std::string> StringMember(const nlohmann::json& object, const char* name);
/// An optional time member, in the query parameters' format: seconds since
/// the epoch (a JSON number, or a string as in ?at=) or an ISO 8601 UTC
/// string; kInvalidArgument naming it for another type or a bad time.
Result<std::optional<Time>> TimeMember(const nlohmann::json& object, const char* name);

/// GET /api/v1/query's parameters: ?action= (required), ?role=, ?at=.
Result<pipeline::ActionQuery> ActionQueryFrom(const ApiRequest& request);
/// {"action", "role", "at", "anchors": [{"anchor_id", "category", "role", "score", "with", "action_id",
/// "phase", "evidence": {"recognition_role", "probability", "affordance", "relatedness"}}], "reason"}
nlohmann::json QueryAnswerJson(const pipeline::QueryAnswer& answer);
/// POST /api/v1/ask's answer: {"question", "kind", ...} by kind (README.md).
nlohmann::json AskAnswerJson(const std::string& question, const pipeline::AskAnswer& answer);
/// {"episode_id", "action", "from", "to", "source", "text", "created",
///  "anchors": [{"anchor_id", "role", "category", "phrase", "trajectory_slot"}]}
nlohmann::json EpisodeJson(const history::EpisodeRecord& episode);
/// An episode id: 1 to 18 digits, not 0. kInvalidArgument naming "episode_id".
Result<std::int64_t> ParseEpisodeId(const std::string& text);

/// An anchor as the API shows it: the `anchors` table's columns and its last position.
nlohmann::json AnchorJson(const history::AnchorRecord& record);
/// {"t": seconds, "x": .., "y": .., "z": ..}
nlohmann::json PositionJson(Time t, const Eigen::Vector3f& p);
/// {"event_id", "t", "kind", "anchor_id", "details"}
nlohmann::json EventJson(const history::EventRecord& record);
/// One pair's recognition: {"action_id", "anchors": [mover, partner], "action",
/// "probability", "start", "last", "end", "samples", "averaged", "mean", "current"}.
nlohmann::json RecognizedActionJson(const pipeline::RecognizedAction& action);
/// {"model": {"state", "kind", "classes"[, "error"]}, "table_frame", "live": [...], "finished": [newest first]}
nlohmann::json ActionsJson(const pipeline::ActionsSnapshot& snapshot);
/// An edge in ConceptNet 5's own JSON-LD shape: {"@id", "@type": "Edge", "rel": {"@id", "label"},
/// "start" and "end": {"@id", "label", "language", "term"}, "weight", "surfaceText", "dataset", "license"}.
nlohmann::json ConceptNetEdgeJson(const affordance::Edge& edge);

}  // namespace anchoring::server

#endif  // ANCHORING_SERVER_SRC_JSON_CODEC_H_
