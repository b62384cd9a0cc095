#include "json_codec.h"

#include <cmath>

namespace anchoring::server {

namespace {
double Round(double value, double scale) { return std::round(value * scale) / scale; }
}  // namespace

nlohmann::json HealthJson(const pipeline::EngineStatus& s, const std::string& version, Time now) {
  nlohmann::json body = {
      {"status", "ok"},
      {"version", version},
      {"source", s.source},
      {"source_state", pipeline::SourceStateName(s.source_state)},
      {"frames_received", s.frames_received},
      {"frame_rate", Round(s.frame_rate, 100)},
      {"frame_width", s.frame_width},
      {"frame_height", s.frame_height},
      {"uptime_s", Round(ToSeconds(now - s.started), 1000)},
  };
  body["last_frame_stamp"] = s.frames_received > 0 ? nlohmann::json(ToSeconds(s.last_frame_stamp)) : nlohmann::json();
  body["percepts"] = s.percepts;
  body["anchors"] = s.anchors;
  body["perception_ms"] = Round(s.perception_ms, 100);
  body["anchoring_ms"] = Round(s.anchoring_ms, 1000);
  body["history"] = !s.db_path.empty();
  body["action_model"] = pipeline::ActionModelStateName(s.action_model);
  body["live_actions"] = s.live_actions;
  if (!s.source_error.empty()) body["source_error"] = s.source_error;
  return body;
}

Status RejectQuery(const ApiRequest& request, std::initializer_list<const char*> allowed) {
  for (const auto& [key, value] : request.query) {
    bool known = false;
    for (const char* name : allowed) known |= key == name;
    if (!known) return InvalidArgumentError("unknown query parameter '" + key + "'").WithDetail("field", key);
  }
  return OkStatus();
}

std::optional<std::string> OptionalQuery(const ApiRequest& request, const char* name) {
  const auto it = request.query.find(name);
  if (it == request.query.end()) return std::nullopt;
  return it->second;
}

Result<std::optional<Time>> TimeQuery(const ApiRequest& request, const char* name) {
  const auto text = OptionalQuery(request, name);
  if (!text) return std::optional<Time>();
  Result<Time> t = ParseTime(*text);
  if (!t.ok()) return InvalidArgumentError(std::string(name) + ": " + t.status().message()).WithDetail("field", name);
  return std::optional<Time>(*t);
}

Result<TimeWindow> WindowQuery(const ApiRequest& request) {
  TimeWindow w;
  ANCHORING_ASSIGN_OR_RETURN(std::optional<Time> from, TimeQuery(request, "from"));
  ANCHORING_ASSIGN_OR_RETURN(std::optional<Time> to, TimeQuery(request, "to"));
  if (from) w.from = *from;
  if (to) w.to = *to;
  if (w.from > w.to)
    return InvalidArgumentError("from (" + FormatTime(w.from) + ") is after to (" + FormatTime(w.to) + ")")
        .WithDetail("field", "from");
  return w;
}

Result<std::size_t> LimitQuery(const ApiRequest& request, std::size_t fallback, std::size_t max) {
  const auto text = OptionalQuery(request, "limit");
  if (!text) return fallback;
  std::size_t value = 0;
  bool digits = !text->empty() && text->size() <= 12;
  for (char c : *text) digits &= c >= '0' && c <= '9';
  if (digits) value = std::stoull(*text);
  if (!digits || value < 1 || value > max)
    return InvalidArgumentError("limit '" + *text + "' is not a whole number from 1 to " + std::to_string(max))
        .WithDetail("field", "limit");
  return value;
}

Result<AnchorId> ParseAnchorId(const std::string& text) {
  bool ok = !text.empty() && text.size() <= 128;
  for (char c : text) ok &= (c >= 'a' && c <= 'z') || (c >= '0' && c <= '9') || c == '-' || c == '_' || c == '.';
  if (!ok) {
    std::string shown = text.substr(0, 64);
    for (char& c : shown)
      if (static_cast<unsigned char>(c) < 0x20 || static_cast<unsigned char>(c) >= 0x7f) c = '?';
    return InvalidArgumentError("'" + shown + "' is not an anchor id (such as coffee-mug-1)")
        .WithDetail("field", "anchor_id");
  }
  return AnchorId(text);
}

nlohmann::json PositionJson(Time t, const Eigen::Vector3f& p) {
  return {{"t", ToSeconds(t)}, {"x", p.x()}, {"y", p.y()}, {"z", p.z()}};
}

nlohmann::json AnchorJson(const history::AnchorRecord& r) {
  const anchors::Anchor& a = r.anchor;
  nlohmann::json distribution = nlohmann::json::object();
  for (const auto& [category, p] : a.category_distribution) distribution[category] = Round(p, 1e4);
  nlohmann::json position;
  const auto series = a.volatile_attributes.find(anchors::kPositionAttribute);
  if (series != a.volatile_attributes.end() && !series->second.empty())
    position = PositionJson(series->second.back().stamp, a.last_position());
  return {{"anchor_id", a.anchor_id.value()},
          {"category", a.category},
          {"confidence", Round(a.confidence, 1e4)},
          {"category_distribution", std::move(distribution)},
          {"state", r.state},
          {"confirmed", a.confirmed},
          {"observations", a.observations},
          {"created", ToSeconds(a.created)},
          {"last_seen", ToSeconds(a.last_seen)},
          {"deleted_at", r.deleted_at ? nlohmann::json(ToSeconds(*r.deleted_at)) : nlohmann::json()},
          {"position", std::move(position)}};
}

nlohmann::json EventJson(const history::EventRecord& r) {
  nlohmann::json details = nlohmann::json::object();
  for (const auto& [k, v] : r.event.details) details[k] = v;
  return {{"event_id", r.event_id},
          {"t", ToSeconds(r.event.stamp)},
          {"kind", anchors::EventKindName(r.event.kind)},
          {"anchor_id", r.event.anchor_id.value()},
          {"details", std::move(details)}};
}

nlohmann::json RecognizedActionJson(const pipeline::RecognizedAction& r) {
  auto probabilities = [](const std::vector<std::pair<std::string, double>>& p) {
    nlohmann::json out = nlohmann::json::object();
    for (const auto& [name, value] : p) out[name] = Round(value, 10000);
    return out;
  };
  return {{"action_id", r.action_id},
          {"anchors", {r.a.value(), r.b.value()}},
          {"action", r.action.empty() ? nlohmann::json() : nlohmann::json(r.action)},
          {"probability", Round(r.probability, 10000)},
          {"start", ToSeconds(r.start)},
          {"last", ToSeconds(r.last)},
          {"end", r.end ? nlohmann::json(ToSeconds(*r.end)) : nlohmann::json()},
          {"samples", r.samples},
          {"averaged", r.averaged},
          {"affords", {{"mover", r.mover_affords ? nlohmann::json(Round(*r.mover_affords, 1000)) : nlohmann::json()},
                       {"partner", r.partner_affords ? nlohmann::json(Round(*r.partner_affords, 1000)) : nlohmann::json()}}},
          {"mean", probabilities(r.mean)},
          {"current", probabilities(r.current)}};
}

nlohmann::json ConceptNetEdgeJson(const affordance::Edge& e) {
  auto node = [](const std::string& uri, const std::string& label) {
    const std::string concept_uri = affordance::ConceptUri(uri);
    const std::string language = concept_uri.size() > 3 ? concept_uri.substr(3, concept_uri.find('/', 3) - 3) : "";
    return nlohmann::json{{"@id", uri}, {"@type", "Node"}, {"label", label}, {"language", language},
                          {"term", concept_uri}};
  };
  return {{"@id", e.uri},
          {"@type", "Edge"},
          {"rel", {{"@id", e.rel}, {"@type", "Relation"}, {"label", e.rel.substr(e.rel.rfind('/') + 1)}}},
          {"start", node(e.start, e.start_label)},
          {"end", node(e.end, e.end_label)},
          {"weight", e.weight},
          {"surfaceText", e.surface_text.empty() ? nlohmann::json() : nlohmann::json(e.surface_text)},
          {"dataset", e.dataset},
          {"license", e.license}};
}

nlohmann::json ActionsJson(const pipeline::ActionsSnapshot& s) {
  nlohmann::json model = {{"state", pipeline::ActionModelStateName(s.model_state)},
                          {"kind", s.model_kind.empty() ? nlohmann::json() : nlohmann::json(s.model_kind)},
                          {"classes", s.classes}};
  if (!s.model_error.empty()) model["error"] = s.model_error;
  nlohmann::json live = nlohmann::json::array(), finished = nlohmann::json::array();
  for (const pipeline::RecognizedAction& r : s.live) live.push_back(RecognizedActionJson(r));
  for (auto it = s.finished.rbegin(); it != s.finished.rend(); ++it) finished.push_back(RecognizedActionJson(*it));
  return {{"model", std::move(model)}, {"table_frame", s.table_frame}, {"live", std::move(live)},
          {"finished", std::move(finished)}};
}

}  // namespace anchoring::server
