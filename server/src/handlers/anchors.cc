// GET /api/v1/anchors, /anchors/{anchor_id}, /anchors/{anchor_id}/history, /events.
#include "handlers/handlers.h"
#include "json_codec.h"

namespace anchoring::server {

namespace {

constexpr std::size_t kMaxLimit = 100'000;

}  // namespace

Result<nlohmann::json> ListAnchors(const ApiRequest& request, const pipeline::Engine& engine) {
  ANCHORING_RETURN_IF_ERROR(RejectQuery(request, {"category", "state", "at"}));
  const auto category = OptionalQuery(request, "category");
  const auto state = OptionalQuery(request, "state");
  if (state && *state != "active" && *state != "lost")
    return InvalidArgumentError("state '" + *state + "' is not 'active' or 'lost'").WithDetail("field", "state");
  ANCHORING_ASSIGN_OR_RETURN(std::optional<Time> at, TimeQuery(request, "at"));
  std::vector<history::AnchorRecord> records;
  if (at) {
    ANCHORING_ASSIGN_OR_RETURN(records, engine.AnchorsAt(*at, category));
  } else {
    for (const anchors::Anchor& a : engine.anchors()->anchors) {
      if (category && a.category != *category) continue;
      history::AnchorRecord r;
      r.anchor = a;
      r.state = anchors::AnchorStateName(a.state);
      records.push_back(std::move(r));
    }
  }
  nlohmann::json list = nlohmann::json::array();
  for (const history::AnchorRecord& r : records)
    if (!state || r.state == *state) list.push_back(AnchorJson(r));
  return nlohmann::json{{"at", at ? nlohmann::json(ToSeconds(*at)) : nlohmann::json()}, {"anchors", std::move(list)}};
}

std::shared_ptr<const std::string> LiveAnchorsCache::Body(const pipeline::Engine& engine) {
  std::shared_ptr<const anchors::AnchorSet> snapshot = engine.anchors();
  {
    std::lock_guard lock(mutex_);
    if (snapshot == snapshot_) return body_;
  }
  ApiRequest bare;
  Result<nlohmann::json> body = ListAnchors(bare, engine);  // never fails without parameters
  auto text = std::make_shared<const std::string>(body.ok() ? body->dump() : "");
  // Serialised outside the lock: two threads may both make it once; the
  // newer snapshot wins.
  std::lock_guard lock(mutex_);
  if (!snapshot_ || snapshot->stamp >= snapshot_->stamp) {
    snapshot_ = std::move(snapshot);
    body_ = text;
  }
  return text;
}

Result<Reply> ListAnchorsCached(const ApiRequest& request, const pipeline::Engine& engine, LiveAnchorsCache& cache) {
  Reply reply;
  if (!request.query.empty()) {
    ANCHORING_ASSIGN_OR_RETURN(reply.body, ListAnchors(request, engine));
    return reply;
  }
  reply.text = *cache.Body(engine);
  reply.content_type = "application/json";
  return reply;
}

Result<nlohmann::json> GetAnchor(const ApiRequest& request, const pipeline::Engine& engine) {
  ANCHORING_RETURN_IF_ERROR(RejectQuery(request, {}));
  ANCHORING_ASSIGN_OR_RETURN(AnchorId id, ParseAnchorId(request.params.at("anchor_id")));
  ANCHORING_ASSIGN_OR_RETURN(history::AnchorRecord record, engine.FindAnchor(id));
  return AnchorJson(record);
}

Result<nlohmann::json> GetAnchorHistory(const ApiRequest& request, const pipeline::Engine& engine) {
  ANCHORING_RETURN_IF_ERROR(RejectQuery(request, {"from", "to", "limit"}));
  ANCHORING_ASSIGN_OR_RETURN(AnchorId id, ParseAnchorId(request.params.at("anchor_id")));
  ANCHORING_ASSIGN_OR_RETURN(TimeWindow window, WindowQuery(request));
  ANCHORING_ASSIGN_OR_RETURN(std::size_t limit, LimitQuery(request, 1000, kMaxLimit));
  ANCHORING_ASSIGN_OR_RETURN(std::vector<history::PositionRecord> samples,
                             engine.History(id, window.from, window.to, limit));
  nlohmann::json list = nlohmann::json::array();
  for (const history::PositionRecord& p : samples) list.push_back(PositionJson(p.t, p.position));
  return nlohmann::json{{"anchor_id", id.value()}, {"samples", std::move(list)}};
}

Result<nlohmann::json> ListEvents(const ApiRequest& request, const pipeline::Engine& engine) {
  ANCHORING_RETURN_IF_ERROR(RejectQuery(request, {"from", "to", "limit", "anchor_id", "kind"}));
  history::EventQuery query;
  ANCHORING_ASSIGN_OR_RETURN(TimeWindow window, WindowQuery(request));
  query.from = window.from;
  query.to = window.to;
  ANCHORING_ASSIGN_OR_RETURN(query.limit, LimitQuery(request, 1000, kMaxLimit));
  if (auto id = OptionalQuery(request, "anchor_id")) {
    ANCHORING_ASSIGN_OR_RETURN(query.anchor_id, ParseAnchorId(*id));
  }
  if (auto kind = OptionalQuery(request, "kind")) {
    if (!anchors::ParseEventKind(*kind))
      return InvalidArgumentError("kind '" + *kind + "' is not one of " + anchors::EventKindNames())
          .WithDetail("field", "kind");
    query.kind = *kind;
  }
  ANCHORING_ASSIGN_OR_RETURN(std::vector<history::EventRecord> events, engine.Events(query));
  nlohmann::json list = nlohmann::json::array();
  for (const history::EventRecord& e : events) list.push_back(EventJson(e));
  return nlohmann::json{{"events", std::move(list)}};
}

}  // namespace anchoring::server
