// GET /api/v1/query and POST /api/v1/ask: the planner's questions
// (pipeline/planner.h answers them; roles and scores are documented there).
#include "handlers/handlers.h"
#include "json_codec.h"

namespace anchoring::server {

Result<nlohmann::json> GetQuery(const ApiRequest& request, const pipeline::Engine& engine) {
  ANCHORING_RETURN_IF_ERROR(RejectQuery(request, {"action", "role", "at"}));
  ANCHORING_ASSIGN_OR_RETURN(pipeline::ActionQuery query, ActionQueryFrom(request));
  ANCHORING_ASSIGN_OR_RETURN(pipeline::QueryAnswer answer, pipeline::QueryAction(engine, query));
  return QueryAnswerJson(answer);
}

Result<nlohmann::json> PostAsk(const ApiRequest& request, const pipeline::Engine& engine) {
  ANCHORING_ASSIGN_OR_RETURN(nlohmann::json body, ParseJsonObject(request.body, {"question"}));
  ANCHORING_ASSIGN_OR_RETURN(std::string question, StringMember(body, "question"));
  ANCHORING_ASSIGN_OR_RETURN(pipeline::AskAnswer answer, pipeline::Ask(engine, question));
  return AskAnswerJson(question, answer);
}

}  // namespace anchoring::server
