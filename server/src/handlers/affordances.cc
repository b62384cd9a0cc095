// GET /api/v1/affordances and the ConceptNet proxy /api/v1/conceptnet/...,
// answered by the engine's ConceptNet service from upstream, its cache or
// the offline base (affordance/conceptnet.h): the X-Anchord-Source header
// (and "source" in the bodies that have one) says which. A request waits at
// most ConceptNet::kProxyWait (50 ms) for upstream.
#include "handlers/handlers.h"
#include "json_codec.h"

namespace anchoring::server {

namespace {

constexpr std::size_t kMaxEdges = 1000;

Reply Sourced(nlohmann::json body, affordance::Source source) {
  Reply reply;
  reply.body = std::move(body);
  reply.headers = {{"X-Anchord-Source", affordance::SourceName(source)}};
  return reply;
}

Result<std::string> RequiredQuery(const ApiRequest& request, const char* name) {
  const auto value = OptionalQuery(request, name);
  if (!value || value->empty())
    return InvalidArgumentError(std::string("the query parameter '") + name + "' is required").WithDetail("field", name);
  return *value;
}

// A node parameter: a ConceptNet URI (/c/en/spoon/n) or plain text ("wooden spoon").
Result<std::optional<std::string>> NodeQuery(const ApiRequest& request, const char* name) {
  const auto value = OptionalQuery(request, name);
  if (!value) return std::optional<std::string>();
  if (value->empty()) return InvalidArgumentError(std::string("'") + name + "' is empty").WithDetail("field", name);
  if (value->rfind("/r/", 0) == 0 || value->rfind("/c/", 0) == 0) return std::optional<std::string>(*value);
  const std::string uri = affordance::ConceptUri(*value);
  if (uri == "/c/en/")
    return InvalidArgumentError(std::string("'") + name + "' has no word").WithDetail("field", name);
  return std::optional<std::string>(uri);
}

nlohmann::json EdgesJson(const std::vector<affordance::Edge>& edges) {
  nlohmann::json list = nlohmann::json::array();
  for (const affordance::Edge& e : edges) list.push_back(ConceptNetEdgeJson(e));
  return list;
}

}  // namespace

Result<Reply> GetAffordance(const ApiRequest& request, const pipeline::Engine& engine) {
  ANCHORING_RETURN_IF_ERROR(RejectQuery(request, {"concept", "action"}));
  ANCHORING_ASSIGN_OR_RETURN(std::string concept_term, RequiredQuery(request, "concept"));
  ANCHORING_ASSIGN_OR_RETURN(std::string action, RequiredQuery(request, "action"));
  ANCHORING_ASSIGN_OR_RETURN(auto answer, engine.Affords(concept_term, action));
  const affordance::Affordance& a = answer.value;
  return Sourced({{"concept", a.concept_uri},
                  {"action", action},
                  {"action_stem", a.action_stem},
                  {"affords", a.affords},
                  {"score", a.score},
                  {"via", a.via},
                  {"edges", EdgesJson(a.edges)},
                  {"source", affordance::SourceName(answer.source)}},
                 answer.source);
}

Result<Reply> ConceptNetQuery(const ApiRequest& request, const pipeline::Engine& engine) {
  ANCHORING_RETURN_IF_ERROR(RejectQuery(request, {"start", "end", "rel", "node", "other", "limit"}));
  affordance::EdgeQuery q;
  ANCHORING_ASSIGN_OR_RETURN(q.start, NodeQuery(request, "start"));
  ANCHORING_ASSIGN_OR_RETURN(q.end, NodeQuery(request, "end"));
  ANCHORING_ASSIGN_OR_RETURN(q.node, NodeQuery(request, "node"));
  ANCHORING_ASSIGN_OR_RETURN(q.other, NodeQuery(request, "other"));
  if (auto rel = OptionalQuery(request, "rel")) {
    if (rel->empty()) return InvalidArgumentError("'rel' is empty").WithDetail("field", "rel");
    q.rel = rel->rfind("/r/", 0) == 0 ? *rel : "/r/" + *rel;
  }
  ANCHORING_ASSIGN_OR_RETURN(q.limit, LimitQuery(request, 50, kMaxEdges));
  ANCHORING_ASSIGN_OR_RETURN(auto edges, engine.ConceptNetQuery(q));
  std::string id = "/query";
  char sep = '?';
  for (const auto& [k, v] : request.query) {
    id += sep + k + "=" + v;
    sep = '&';
  }
  return Sourced({{"@id", id}, {"edges", EdgesJson(edges.value)}}, edges.source);
}

Result<Reply> ConceptNetNode(const ApiRequest& request, const pipeline::Engine& engine) {
  ANCHORING_RETURN_IF_ERROR(RejectQuery(request, {"limit"}));
  const std::string uri = "/c/" + request.params.at("language") + "/" + request.params.at("term");
  affordance::EdgeQuery q;
  q.node = uri;
  ANCHORING_ASSIGN_OR_RETURN(q.limit, LimitQuery(request, 50, kMaxEdges));
  ANCHORING_ASSIGN_OR_RETURN(auto edges, engine.ConceptNetQuery(q));
  return Sourced({{"@id", uri}, {"edges", EdgesJson(edges.value)}}, edges.source);
}

Result<Reply> ConceptNetRelatedness(const ApiRequest& request, const pipeline::Engine& engine) {
  ANCHORING_RETURN_IF_ERROR(RejectQuery(request, {"node1", "node2"}));
  ANCHORING_ASSIGN_OR_RETURN(std::string node1, RequiredQuery(request, "node1"));
  ANCHORING_ASSIGN_OR_RETURN(std::string node2, RequiredQuery(request, "node2"));
  ANCHORING_ASSIGN_OR_RETURN(auto related, engine.ConceptNetRelatedness(node1, node2));
  return Sourced({{"@id", "/relatedness?node1=" + affordance::ConceptUri(node1) + "&node2=" + affordance::ConceptUri(node2)},
                  {"value", related.value.value},
                  {"measure", related.value.measure}},
                 related.source);
}

Result<Reply> ConceptNetUri(const ApiRequest& request, const pipeline::Engine& engine) {
  ANCHORING_RETURN_IF_ERROR(RejectQuery(request, {"language", "text"}));
  ANCHORING_ASSIGN_OR_RETURN(std::string language, RequiredQuery(request, "language"));
  ANCHORING_ASSIGN_OR_RETURN(std::string text, RequiredQuery(request, "text"));
  ANCHORING_ASSIGN_OR_RETURN(auto uri, engine.ConceptNetUri(language, text));
  return Sourced({{"@id", uri.value}}, uri.source);
}

}  // namespace anchoring::server
