// GET /api/v1/actions: the online action recognition, live and just finished.
// The past is in /api/v1/events?kind=action (the history).
#include "handlers/handlers.h"
#include "json_codec.h"

namespace anchoring::server {

Result<nlohmann::json> ListActions(const ApiRequest& request, const pipeline::Engine& engine) {
  ANCHORING_RETURN_IF_ERROR(RejectQuery(request, {"anchor_id"}));
  std::optional<AnchorId> anchor;
  if (auto id = OptionalQuery(request, "anchor_id")) {
    ANCHORING_ASSIGN_OR_RETURN(anchor, ParseAnchorId(*id));
  }
  std::shared_ptr<const pipeline::ActionsSnapshot> snapshot = engine.actions();
  if (!anchor) return ActionsJson(*snapshot);
  pipeline::ActionsSnapshot only = *snapshot;
  auto other = [&](const pipeline::RecognizedAction& r) { return r.a != *anchor && r.b != *anchor; };
  std::erase_if(only.live, other);
  std::erase_if(only.finished, other);
  return ActionsJson(only);
}

}  // namespace anchoring::server
