// POST /api/v1/sentences (label a time window with a sentence: a stored
// episode) and GET /api/v1/episodes[/{episode_id}].
#include "handlers/handlers.h"
#include "json_codec.h"

namespace anchoring::server {

Result<Reply> PostSentence(const ApiRequest& request, pipeline::Engine& engine) {
  ANCHORING_ASSIGN_OR_RETURN(nlohmann::json body, ParseJsonObject(request.body, {"text", "from", "to"}));
  ANCHORING_ASSIGN_OR_RETURN(std::string text, StringMember(body, "text"));
  ANCHORING_ASSIGN_OR_RETURN(std::optional<Time> from, TimeMember(body, "from"));
  ANCHORING_ASSIGN_OR_RETURN(std::optional<Time> to, TimeMember(body, "to"));
  if (!from) return InvalidArgumentError("member 'from' is required").WithDetail("field", "from");
  if (!to) return InvalidArgumentError("member 'to' is required").WithDetail("field", "to");
  ANCHORING_ASSIGN_OR_RETURN(history::EpisodeRecord episode, engine.LabelEpisode(text, *from, *to));
  Reply reply;
  reply.body = EpisodeJson(episode);
  reply.headers = {{"Location", "/api/v1/episodes/" + std::to_string(episode.episode_id)}};
  reply.status = 201;
  return reply;
}

Result<nlohmann::json> ListEpisodes(const ApiRequest& request, const pipeline::Engine& engine) {
  ANCHORING_RETURN_IF_ERROR(RejectQuery(request, {"action", "limit"}));
  history::EpisodeQuery query;
  query.action = OptionalQuery(request, "action");
  if (query.action && !language::ActionOfVerb(*query.action))
    return InvalidArgumentError("unknown action '" + *query.action + "' (one of pour, put, stir, grate, slice, or a synonym)")
        .WithDetail("field", "action")
        .WithDetail("words", *query.action);
  if (query.action) query.action = language::ActionOfVerb(*query.action);
  ANCHORING_ASSIGN_OR_RETURN(query.limit, LimitQuery(request, 100, 10'000));
  ANCHORING_ASSIGN_OR_RETURN(std::vector<history::EpisodeRecord> episodes, engine.Episodes(query));
  nlohmann::json list = nlohmann::json::array();
  for (const history::EpisodeRecord& e : episodes) list.push_back(EpisodeJson(e));
  return nlohmann::json{{"episodes", std::move(list)}};
}

Result<nlohmann::json> GetEpisode(const ApiRequest& request, const pipeline::Engine& engine) {
  ANCHORING_RETURN_IF_ERROR(RejectQuery(request, {}));
  ANCHORING_ASSIGN_OR_RETURN(std::int64_t id, ParseEpisodeId(request.params.at("episode_id")));
  ANCHORING_ASSIGN_OR_RETURN(history::EpisodeRecord episode, engine.FindEpisode(id));
  return EpisodeJson(episode);
}

}  // namespace anchoring::server
