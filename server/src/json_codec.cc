#include "json_codec.h"

#include <cmath>
#include <set>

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

Result<nlohmann::json> ParseJsonObject(const std::string& body, std::initializer_list<const char*> allowed) {
  // A member given twice is rejected: nlohmann keeps the last silently.
  std::vector<std::set<std::string>> keys;  // one set per open object
  std::string repeated;
  const nlohmann::json::parser_callback_t callback = [&](int, nlohmann::json::parse_event_t event, nlohmann::json& parsed) {
    using Event = nlohmann::json::parse_event_t;
    if (event == Event::object_start) keys.emplace_back();
    if (event == Event::object_end && !keys.empty()) keys.pop_back();
    if (event == Event::key && !keys.empty() && !keys.back().insert(parsed.get<std::string>()).second && repeated.empty())
      repeated = parsed.get<std::string>();
    return true;
  };
  nlohmann::json object;
  try {
    object = nlohmann::json::parse(body, callback);
  } catch (const nlohmann::json::parse_error& e) {
    return InvalidArgumentError("the body is not valid JSON (at byte " + std::to_string(e.byte) + ")")
        .WithDetail("field", "body")
        .WithDetail("offset", std::to_string(e.byte));
  }
  if (!object.is_object())
    return InvalidArgumentError("the body must be a JSON object, not " + std::string(object.type_name()))
        .WithDetail("field", "body");
  if (!repeated.empty())
    return InvalidArgumentError("member '" + repeated + "' is given twice").WithDetail("field", repeated);
  for (const auto& [key, value] : object.items()) {
    bool known = false;
    for (const char* name : allowed) known |= key == name;
    if (!known) {
      std::string names;
      for (const char* name : allowed) names += (names.empty() ? "" : ", ") + std::string(name);
      return InvalidArgumentError("unknown member '" + key + "' (known: " + names + ")").WithDetail("field", key);
    }
  }
  return object;
}

Result<std::string> StringMember(const nlohmann::json& object, const char* name) {
  const auto it = object.find(name);
  if (it == object.end())
    return InvalidArgumentError("member '" + std::string(name) + "' is required").WithDetail("field", name);
  if (!it->is_string())
    return InvalidArgumentError("member '" + std::string(name) + "' must be a string, not " + it->type_name())
        .WithDetail("field", name);
  return it->get<std::string>();
}

Result<std::optional<Time>> TimeMember(const nlohmann::json& object, const char* name) {
  const auto it = object.find(name);
  if (it == object.end() || it->is_null()) return std::optional<Time>();
  Result<Time> t = InvalidArgumentError("");
  if (it->is_number()) {
    t = ParseTime(it->dump());  // the same bounds as ?at=
  } else if (it->is_string()) {
    t = ParseTime(it->get<std::string>());
  } else {
    return InvalidArgumentError("member '" + std::string(name) + "' must be a time (seconds or ISO 8601), not " +
                                it->type_name())
        .WithDetail("field", name);
  }
  if (!t.ok()) return InvalidArgumentError(std::string(name) + ": " + t.status().message()).WithDetail("field", name);
  return std::optional<Time>(*t);
}

Result<pipeline::ActionQuery> ActionQueryFrom(const ApiRequest& request) {
  pipeline::ActionQuery q;
  const std::optional<std::string> action = OptionalQuery(request, "action");
  if (!action || action->empty())
    return InvalidArgumentError("query parameter 'action' is required (pour, put, stir, grate or slice)")
        .WithDetail("field", "action");
  q.action = *action;
  q.role = OptionalQuery(request, "role");
  ANCHORING_ASSIGN_OR_RETURN(q.at, TimeQuery(request, "at"));
  return q;
}

namespace {

nlohmann::json OrNull(const std::string& s) { return s.empty() ? nlohmann::json() : nlohmann::json(s); }

nlohmann::json QueryAnchorJson(const pipeline::QueryAnchor& a) {
  nlohmann::json affordance;
  if (a.affordance) {
    const affordance::Affordance& v = a.affordance->value;
    nlohmann::json edges = nlohmann::json::array();
    for (const affordance::Edge& e : v.edges) edges.push_back(ConceptNetEdgeJson(e));
    affordance = {{"concept", v.concept_uri}, {"affords", v.affords}, {"score", Round(v.score, 1e4)},
                  {"source", affordance::SourceName(a.affordance->source)}, {"edges", std::move(edges)},
                  {"via", v.via}};
  }
  nlohmann::json relatedness;
  if (a.relatedness)
    relatedness = {{"value", Round(a.relatedness->value.value, 1e4)}, {"measure", a.relatedness->value.measure},
                   {"source", affordance::SourceName(a.relatedness->source)}};
  return {{"anchor_id", a.anchor_id.value()},
          {"category", a.category},
          {"role", a.role},
          {"score", Round(a.score, 1e4)},
          {"with", a.with.value()},
          {"action_id", a.action_id},
          {"phase", a.phase},
          {"evidence",
           {{"recognition_role", a.recognition_role},
            {"probability", Round(a.probability, 1e4)},
            {"affordance", std::move(affordance)},
            {"relatedness", std::move(relatedness)}}}};
}

}  // namespace

nlohmann::json QueryAnswerJson(const pipeline::QueryAnswer& answer) {
  nlohmann::json anchors = nlohmann::json::array();
  for (const pipeline::QueryAnchor& a : answer.anchors) anchors.push_back(QueryAnchorJson(a));
  return {{"action", answer.action},
          {"role", answer.role ? nlohmann::json(*answer.role) : nlohmann::json()},
          {"at", answer.at ? nlohmann::json(ToSeconds(*answer.at)) : nlohmann::json()},
          {"anchors", std::move(anchors)},
          {"reason", OrNull(answer.reason)}};
}

nlohmann::json AskAnswerJson(const std::string& question, const pipeline::AskAnswer& answer) {
  nlohmann::json body = {{"question", question}, {"kind", language::QuestionKindName(answer.question.kind)}};
  if (answer.query) {
    body["action"] = answer.query->action;
    body["role"] = answer.query->role ? nlohmann::json(*answer.query->role) : nlohmann::json();
    body["anchors"] = QueryAnswerJson(*answer.query)["anchors"];
  } else if (answer.question.kind == language::QuestionKind::kWhere) {
    body["object"] = answer.question.object->text;
    body["categories"] = answer.question.object->categories;
    nlohmann::json anchors = nlohmann::json::array();
    for (const history::AnchorRecord& r : answer.where) anchors.push_back(AnchorJson(r));
    body["anchors"] = std::move(anchors);
  } else {
    body["agent"] = OrNull(answer.question.agent);
    nlohmann::json actions = nlohmann::json::array();
    for (const pipeline::RecognizedAction& r : answer.doing) actions.push_back(RecognizedActionJson(r));
    body["actions"] = std::move(actions);
  }
  body["reason"] = OrNull(answer.reason);
  return body;
}

nlohmann::json EpisodeJson(const history::EpisodeRecord& e) {
  nlohmann::json anchors = nlohmann::json::array();
  for (const history::EpisodeAnchor& a : e.anchors)
    anchors.push_back({{"anchor_id", a.anchor_id.value()},
                       {"role", a.role},
                       {"category", a.category},
                       {"phrase", a.phrase},
                       {"trajectory_slot", OrNull(a.trajectory_slot)}});
  return {{"episode_id", e.episode_id}, {"action", e.action},         {"from", ToSeconds(e.from)},
          {"to", ToSeconds(e.to)},      {"source", e.source},         {"text", OrNull(e.text)},
          {"created", ToSeconds(e.created)}, {"anchors", std::move(anchors)}};
}

Result<std::int64_t> ParseEpisodeId(const std::string& text) {
  bool digits = !text.empty() && text.size() <= 18 && text[0] != '0';
  for (char c : text) digits &= c >= '0' && c <= '9';
  if (!digits) {
    std::string shown = text.substr(0, 32);
    for (char& c : shown)
      if (static_cast<unsigned char>(c) < 0x20 || static_cast<unsigned char>(c) >= 0x7f) c = '?';
    return InvalidArgumentError("'" + shown + "' is not an episode id (a positive whole number)")
        .WithDetail("field", "episode_id");
  }
  return static_cast<std::int64_t>(std::stoll(text));
}

}  // namespace anchoring::server
