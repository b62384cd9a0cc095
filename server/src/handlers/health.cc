#include "handlers/handlers.h"
#include "json_codec.h"

namespace anchoring::server {

Result<nlohmann::json> GetHealth(const ApiRequest& request, const pipeline::Engine& engine, const std::string& version) {
  ANCHORING_RETURN_IF_ERROR(RejectQuery(request, {}));
  return HealthJson(engine.status(), version, SystemClock().Now());
}

}  // namespace anchoring::server
