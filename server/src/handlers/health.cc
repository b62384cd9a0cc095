#include "handlers/handlers.h"
#include "json_codec.h"

namespace anchoring::server {

Result<nlohmann::json> GetHealth(const ApiRequest& request, const pipeline::Engine& engine, const std::string& version) {
  ANCHORING_RETURN_IF_ERROR(RejectQuery(request, {}));
  return HealthJson(engine.status(), version, SystemClock().Now());
}

void AddRoutes(Router& router, const pipeline::Engine& engine, const ServerOptions& options) {
  router.Add("GET", "/api/v1/health",
             [&engine, version = options.version](const ApiRequest& r) { return GetHealth(r, engine, version); });
}

}  // namespace anchoring::server
